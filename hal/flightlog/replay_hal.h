// Replay HAL: Camera, Imu, Rangefinder and FcuLink fakes fed from a flight log (log_format.h),
// so the application runs on recorded inputs exactly as it ran on the live ones.
//
// ReplayHal reads the log's records in order (LogSequence: all files of a log, corrupt or
// torn parts skipped and counted) and advance_to(t) applies every record logged at or before
// loop time t: a frame becomes the camera's newest frame, an IMU / rangefinder sample the
// newest sample, FCU (and ground-station) rx bytes are queued for FcuLink::read(). The driver sets its virtual
// clock to next_time() before each step, so the app sees the inputs at the loop times at which
// the live app saw them. Recorded outputs (FCU tx bytes, app records type >= kAppFirst) are
// collected as the expectation a replay is compared with; what the app writes during replay
// is captured by ReplayFcuLink::written().
// Semantics kept from the live HAL: grab() delivers the newest frame once (an older frame
// overwritten before a grab is lost, as on a live camera), a recorded failed grab
// (kCameraEvent) returns its status once, kEndOfStream after the log's end. A decimated frame
// (kFrameDecimated) has no pixels: it is counted in frames_missing() and not delivered, so an
// exact replay needs a log recorded with frame_decimation = 1.
// Host-side code: buffers are sized at open()/first frame; grab()/latest()/read() never allocate.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/flightlog/log_reader.h"
#include "hal/interfaces/hal.h"

namespace kestrel::hal::flightlog {

// All records of a log (one file or a directory of rotated files) in order.
class LogSequence {
 public:
  bool open(const std::string& path, std::string& err);
  // kOk with a record, kCorrupt / kTornTail (skipped, reading goes on), kEnd after the last
  // file. A file that is not a log stops the sequence with its status (kBadFileHeader, ...).
  ReadStatus next(RecordView& out);
  ReaderStats stats() const;
  const std::vector<std::string>& files() const { return files_; }
  // Headers of the files opened so far (all of them after kEnd).
  const std::vector<FileHeader>& headers() const { return headers_; }
  const std::string& error() const { return error_; }

 private:
  std::vector<std::string> files_;
  std::vector<FileHeader> headers_;
  std::size_t index_ = 0;
  bool file_open_ = false;
  LogReader reader_;
  ReaderStats done_{};
  std::string error_;
};

class ReplayCamera final : public Camera {
 public:
  CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) override;
  CameraInfo info() const override { return info_; }
  const char* last_error() const override { return error_; }

 private:
  friend class ReplayHal;
  void set_frame(const FrameHeaderPayload& h, const std::uint8_t* planes, std::size_t n);
  CameraInfo info_{};
  std::vector<std::uint8_t> planes_;
  FrameHeaderPayload frame_{};
  bool have_frame_ = false, delivered_ = true;
  bool have_event_ = false;
  CameraStatus event_ = CameraStatus::kNoFrame;
  bool ended_ = false;
  const char* error_ = "recorded camera error";
};

class ReplayImu final : public Imu {
 public:
  SensorStatus latest(ImuSample& out) const override {
    if (!have_) return SensorStatus::kNoData;
    out = s_;
    return SensorStatus::kOk;
  }

 private:
  friend class ReplayHal;
  ImuSample s_{};
  bool have_ = false;
};

class ReplayRangefinder final : public Rangefinder {
 public:
  SensorStatus latest(RangeSample& out) const override {
    if (!have_) return SensorStatus::kNoData;
    out = s_;
    return SensorStatus::kOk;
  }

 private:
  friend class ReplayHal;
  RangeSample s_{};
  bool have_ = false;
};

class ReplayFcuLink final : public FcuLink {
 public:
  static constexpr std::size_t kRxCapacity = 1u << 16;
  ReplayFcuLink() : rx_(kRxCapacity) {}
  // read() returns the bytes of one recorded read at a time (applied so far), as the live link
  // returned them.
  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override;
  LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override;
  // write() accepts as many bytes as the live link accepted for the corresponding write (the
  // kFcuTx records applied so far, in order); none pending -> kWouldBlock with n = 0 (the live
  // link took nothing, which the recorder does not log).
  // Everything the app wrote (and the replay link accepted) during the replay.
  const std::vector<std::uint8_t>& written() const { return tx_; }
  void reserve_written(std::size_t n) { tx_.reserve(n); }
  std::uint64_t rx_dropped() const { return rx_dropped_; }

 private:
  friend class ReplayHal;
  void push_rx(const std::uint8_t* p, std::size_t n);
  std::vector<std::uint8_t> rx_;
  std::size_t rx_head_ = 0, rx_size_ = 0;
  std::vector<std::uint32_t> reads_;  // bytes of each live read not yet read again, FIFO
  std::size_t read_head_ = 0;
  std::vector<std::uint8_t> tx_;
  std::vector<std::uint32_t> accept_;  // accepted lengths of the live writes, FIFO
  std::size_t accept_head_ = 0;
  std::uint64_t rx_dropped_ = 0;
  bool ended_ = false;
};

struct RecordedOutput {
  std::uint16_t type = 0;
  std::int64_t t_ns = 0;
  std::vector<std::uint8_t> payload;
};

class ReplayHal {
 public:
  bool open(const std::string& log_path, std::string& err);
  // Loop time of the next record; false at the end of the log.
  bool next_time(std::int64_t& t_ns);
  // Applies every record with t_ns <= t. Returns the number applied.
  std::size_t advance_to(std::int64_t t_ns);
  bool at_end();

  ReplayCamera& camera() { return camera_; }
  ReplayImu& imu() { return imu_; }
  ReplayRangefinder& rangefinder() { return range_; }
  ReplayFcuLink& fcu() { return fcu_; }
  ReplayFcuLink& gcs() { return gcs_; }  // the ground station's link (kGcsRx / kGcsTx)

  // Outputs the live run recorded (app records and FCU tx bytes), in log order.
  const std::vector<RecordedOutput>& recorded_outputs() const { return outputs_; }
  const std::vector<std::uint8_t>& recorded_fcu_tx() const { return fcu_tx_; }
  const std::vector<std::uint8_t>& recorded_gcs_tx() const { return gcs_tx_; }
  // First kSessionInfo payload (as text), if any.
  const std::string& session_info() const { return session_info_; }
  // Called with every app record (type >= kAppFirst) when it is applied: app-level inputs (a
  // request the live app took between two clock reads) are made again through it.
  void set_app_record_hook(void (*fn)(void* ctx, const RecordView& v), void* ctx) {
    app_hook_ = fn;
    app_hook_ctx_ = ctx;
  }

  std::uint64_t frames() const { return frames_; }
  std::uint64_t frames_missing() const { return frames_missing_; }
  std::uint64_t bad_payloads() const { return bad_payloads_; }  // records whose payload did not decode
  ReaderStats log_stats() const { return seq_.stats(); }
  const LogSequence& sequence() const { return seq_; }

 private:
  bool peek();
  void apply(const RecordView& v);
  LogSequence seq_;
  RecordView pending_{};
  bool have_pending_ = false, ended_ = false;
  ReplayCamera camera_;
  ReplayImu imu_;
  ReplayRangefinder range_;
  ReplayFcuLink fcu_, gcs_;
  std::vector<RecordedOutput> outputs_;
  std::vector<std::uint8_t> fcu_tx_, gcs_tx_;
  std::string session_info_;
  void (*app_hook_)(void*, const RecordView&) = nullptr;
  void* app_hook_ctx_ = nullptr;
  std::uint64_t frames_ = 0, frames_missing_ = 0, bad_payloads_ = 0;
};

}  // namespace kestrel::hal::flightlog
