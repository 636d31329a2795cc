// Flight recorder: logs everything the HAL delivers (camera info, frames, optionally decimated,
// grab events, attitude/IMU, rangefinder, FCU bytes both ways) and the app's key outputs as
// opaque typed records into a versioned, CRC-framed binary log (format: log_format.h).
//
// Producer side (the loop, one thread): log_*() frame a record into a lock-free SPSC ring
// (LogRing) over storage the caller allocated once at init. They never block, never allocate,
// never touch the file; when the ring is full the record is dropped and counted.
// Consumer side (a low-priority task, any one thread): flush(max_bytes) moves at most about
// max_bytes of committed records to the file (plus, at the start of each record, one CRC pass
// over that record), rotating files at record boundaries when a file would exceed
// max_file_bytes and deleting the oldest so that at most max_files exist. It computes the CRCs
// (so the loop does not), then fdatasync()s when sync_on_flush is set: a record flush() has
// completed survives power loss. I/O errors are counted, the file is abandoned, the next
// record opens a new file; the loop is never affected. A file preamble (set_file_preamble:
// the app's configuration record) is written at the start of every file after the session's
// first, so a log whose first files were rotated out or lost still carries it.
// Capacity limits: one record <= kMaxPayloadBytes and <= the ring size; paths < 240 chars.
#pragma once
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "hal/flightlog/log_format.h"
#include "hal/flightlog/log_ring.h"
#include "hal/interfaces/camera.h"
#include "hal/interfaces/imu.h"
#include "hal/interfaces/rangefinder.h"

namespace kestrel::hal::flightlog {

enum class LogStatus : std::uint8_t {
  kOk = 0,
  kDropped,          // ring full: the record was not logged (counted)
  kTooLarge,         // record larger than kMaxPayloadBytes or the ring
  kNotOpen,          // open() not called / failed
  kInvalidArgument,  // bad config, null data, invalid frame
  kIoError,          // file create / write / sync failed (see stats)
  kSkipped,          // frame not stored because of decimation (a small marker record was logged)
};

constexpr const char* to_string(LogStatus s) {
  switch (s) {
    case LogStatus::kOk: return "ok";
    case LogStatus::kDropped: return "dropped (ring full)";
    case LogStatus::kTooLarge: return "record too large";
    case LogStatus::kNotOpen: return "not open";
    case LogStatus::kInvalidArgument: return "invalid argument";
    case LogStatus::kIoError: return "i/o error";
    case LogStatus::kSkipped: return "skipped (decimation)";
  }
  return "?";
}

struct RecorderConfig {
  const char* dir = ".";
  const char* prefix = "flight";
  std::uint64_t max_file_bytes = 64ull << 20;
  std::uint32_t max_files = 8;          // oldest files beyond this are deleted
  std::uint32_t frame_decimation = 1;   // store every Nth frame (1 = all; 0 = none)
  bool frame_colour = false;            // store chroma planes too
  bool sync_on_flush = true;            // fdatasync after each flush that wrote data
  std::uint64_t session_id = 0;
};

struct RecorderStats {
  std::uint64_t records_logged = 0;   // committed to the ring
  std::uint64_t records_dropped = 0;  // ring full / too large
  std::uint64_t records_written = 0;  // completely written to a file
  std::uint64_t records_lost_io = 0;  // abandoned because of an I/O error
  std::uint64_t bytes_written = 0;
  std::uint64_t files_opened = 0;
  std::uint64_t files_deleted = 0;
  std::uint64_t io_errors = 0;
  std::uint64_t frames_seen = 0, frames_stored = 0;
};

struct FlushResult {
  std::size_t bytes = 0;         // bytes written to files in this call
  std::size_t records = 0;       // records completed in this call
  bool more = false;             // committed data is still waiting
  LogStatus status = LogStatus::kOk;
};

class FlightRecorder {
 public:
  static constexpr std::size_t kPathMax = 256;
  static constexpr std::size_t kRingHeaderBytes = 16;  // type, flags, len, t_ns in the ring
  static constexpr std::size_t kMaxPreambleBytes = 16384;

  // ring_storage: power-of-two sized, owned by the caller, alive as long as the recorder.
  FlightRecorder(std::uint8_t* ring_storage, std::size_t ring_bytes) : ring_(ring_storage, ring_bytes) {}
  ~FlightRecorder();
  FlightRecorder(const FlightRecorder&) = delete;
  FlightRecorder& operator=(const FlightRecorder&) = delete;

  // Init time: checks the config, creates the directory if needed, numbers the first file
  // after any existing <prefix>_NNNNNN.klog and deletes old ones beyond max_files.
  LogStatus open(const RecorderConfig& cfg);
  bool is_open() const { return open_; }

  // ---- producer (loop) side ----
  LogStatus log_camera_info(std::int64_t t_ns, const CameraInfo& info);
  LogStatus log_frame(std::int64_t t_ns, const FrameView& frame);
  LogStatus log_camera_event(std::int64_t t_ns, CameraStatus status);
  LogStatus log_imu(std::int64_t t_ns, const ImuSample& s);
  LogStatus log_range(std::int64_t t_ns, const RangeSample& s);
  LogStatus log_fcu_rx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n);
  LogStatus log_fcu_tx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n);
  // The ground-station link's bytes (kGcsRx / kGcsTx).
  LogStatus log_gcs_rx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n);
  LogStatus log_gcs_tx(std::int64_t t_ns, const std::uint8_t* data, std::size_t n);
  // Any record (app outputs: type >= kAppFirst; the recorder does not look inside).
  LogStatus log_record(std::uint16_t type, std::int64_t t_ns, const void* payload, std::size_t n);

  // Init time, once, any thread (the consumer may already run): the record written after the
  // file header of every file but the session's first (that one gets it through the ring).
  LogStatus set_file_preamble(std::uint16_t type, std::int64_t t_ns, const void* payload, std::size_t n);

  // ---- consumer (recorder task) side ----
  FlushResult flush(std::size_t max_bytes);
  // Flushes everything committed so far, then closes the current file.
  LogStatus close();

  RecorderStats stats() const;
  // Path of the file being written ("" if none); consumer thread only.
  const char* current_path() const { return path_; }
  std::uint32_t current_seq() const { return seq_; }

 private:
  LogStatus log_bytes(RecordType type, std::int64_t t_ns, const std::uint8_t* data, std::size_t n);
  LogStatus commit_record(std::uint16_t type, std::int64_t t_ns, const void* a, std::size_t na, const void* b,
                          std::size_t nb);
  bool open_next_file();
  void close_file();
  bool write_all(const void* p, std::size_t n);
  void make_path(std::uint32_t seq, char* out) const;
  bool write_preamble();

  LogRing ring_;
  RecorderConfig cfg_{};
  char dir_[kPathMax] = {};
  char prefix_[64] = {};
  bool open_ = false;
  // consumer state
  int fd_ = -1;
  std::uint32_t seq_ = 0;          // sequence number of the current (or next) file
  std::uint64_t file_bytes_ = 0;
  std::uint64_t file_start_bytes_ = 0;  // header (+ preamble) of the current file
  std::uint32_t first_seq_ = 0;         // the session's first file
  std::size_t rec_remaining_ = 0;  // payload bytes of the current record still to write
  bool rec_discard_ = false;       // current record is being dropped (I/O error)
  char path_[kPathMax + 96] = {};
  // producer state
  std::uint64_t frame_index_ = 0;
  // preamble (written once at init, then read by the consumer after preamble_set_)
  std::array<std::uint8_t, kMaxPreambleBytes> preamble_{};
  std::size_t preamble_len_ = 0;
  std::uint16_t preamble_type_ = 0;
  std::int64_t preamble_t_ns_ = 0;
  std::atomic<bool> preamble_set_{false};
  // counters (relaxed atomics: written by one side, read by anyone)
  std::atomic<std::uint64_t> logged_{0}, dropped_{0}, written_{0}, lost_io_{0}, bytes_{0}, files_opened_{0},
      files_deleted_{0}, io_errors_{0}, frames_seen_{0}, frames_stored_{0};
};

}  // namespace kestrel::hal::flightlog
