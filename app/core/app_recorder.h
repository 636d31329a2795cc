// The Application's flight recorder (issue 8 item 2) and the layouts of its app records.
//
// When AppConfig::recorder.enabled is set, the Application constructs one AppRecorder: it
// allocates the producer ring once (ring_mib), and wrap() puts the recording decorators
// (hal/flightlog/recording_hal.h) in front of the camera, FCU link, IMU and rangefinder the
// Application was given, so the log holds exactly the inputs the tasks consumed, stamped with
// the loop clock. The Application adds its key outputs as app records (below). File I/O is off
// the real-time path: open() starts a writer thread (normal scheduling, never the loop's
// SCHED_FIFO) that moves committed records to the file in chunks of at most flush_kib
// (rotation, CRCs and fdatasync are FlightRecorder's); the 10 Hz recorder task only hands over
// (handover(): wakes the writer, never blocks, never touches the file). However slow the disk,
// the loop goes on; a full ring drops the record and counts it (kAppRecorderDrops).
//
// App record layouts (type >= kAppFirst; little-endian, fixed order, written by encode_*):
//   kAppConfig   once at init: "KCFG", layout fingerprint, t0 of the executive, which HAL
//                devices were bound, the resolved camera intrinsics and every AppConfig key the
//                loop's outputs depend on (same build: a replay rebuilds the configuration from
//                it), with the gains params_file tuned; not the signing key (flagged only)
//   kAppVision   after every processed frame: frame seq, frame t_ns, statuses, H valid + H,
//                measurement count, every track (id, good, pos, vel, cov, box, ratios, ages),
//                selection (state, status, target id, has_target)
//   kAppSetpoint after every control step: state, mode, reason, target id, accel, vel, yaw,
//                yaw rate, validity flags, t_ns
//   kAppClock    every read of the loop clock by the executive and the tasks after the log was
//                opened (no payload: the record's t_ns is the value read). A replay returns the
//                same values in the same order, so the executive skips the same frames and the
//                tasks see the same times as the live run, real-time (POSIX clock) or virtual;
//                the input records logged between two reads are applied before the app sees
//                the second value. (The decorators stamp with the unrecorded clock.)
//   kAppRequest  an engage/disengage request made through Application::engage()/disengage()
//                (from outside the task table), when the fcu_rx task takes it: u8 kAppRequest*
//                (an input: the replay makes the same request, the task takes it at the same read)
#pragma once
#include <cstddef>
#include <cstdint>
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "algo/control/setpoint.h"
#include "app/core/app_config.h"
#include "app/core/vision_pipeline.h"
#include "hal/flightlog/log_writer.h"
#include "hal/flightlog/recording_hal.h"

namespace kestrel::app {

struct AppHal;

enum class AppRecordType : std::uint16_t {
  kAppConfig = 0x100,
  kAppVision = 0x101,
  kAppSetpoint = 0x102,
  kAppClock = 0x103,
  kAppRecorderDrops = 0x104,  // u64 records dropped so far (ring full), logged when it grows
  kAppRequest = 0x105,        // u8: an external engage/disengage request taken by the fcu_rx task
};
enum : std::uint8_t { kAppRequestNone = 0, kAppRequestEngage = 1, kAppRequestDisengage = 2 };
constexpr std::uint16_t to_u16(AppRecordType t) { return static_cast<std::uint16_t>(t); }

// HAL devices bound in the recorded run (the replay binds the same replay fakes).
enum AppHalFlags : std::uint32_t {
  kHalFcuLink = 1u << 0,
  kHalImu = 1u << 1,
  kHalRangefinder = 1u << 2,
  kHalCostClock = 1u << 3,  // task cost measured on a separate (unrecorded) clock
  kHalTlog = 1u << 4,       // a .tlog was written (FcuProtocol reads the loop clock to stamp it)
  kHalGcsLink = 1u << 5,    // a ground station's link (gcs.udp)
};

constexpr std::size_t kMaxVisionRecordBytes = 128 + 116 * algo::kMaxTracks;  // fixed part + per track
constexpr std::size_t kSetpointRecordBytes = 64;
constexpr std::size_t kMaxConfigRecordBytes = 16384;

std::size_t encode_vision_record(const VisionOutput& v, std::uint64_t frame_seq, std::int64_t frame_t_ns,
                                 std::uint8_t* out);
std::size_t encode_setpoint_record(const algo::Setpoint& sp, std::uint8_t* out);

// Configuration record: everything a replay needs to rebuild the run's AppConfig.
struct RecordedConfig {
  AppConfig cfg;              // camera size/fps, intrinsics (override set), mount, control, ...
  std::int64_t t0_ns = 0;     // release of the executive's frame 0
  std::uint32_t hal_flags = 0;
  std::uint32_t layout = 0;   // fingerprint of the struct layouts of the build that wrote it
  bool signed_link = false;   // the run signed its MAVLink (the key is not in the log)
};
std::size_t encode_config_record(const AppConfig& cfg, const algo::CameraIntrinsics& k, std::int64_t t0_ns,
                                 std::uint32_t hal_flags, std::uint8_t* out, std::size_t cap);
// false + message: too short, not a config record, or written by a build whose layouts differ.
bool decode_config_record(const std::uint8_t* p, std::size_t n, RecordedConfig& out, std::string& err);
std::uint32_t config_layout_fingerprint();

// The loop clock as the Application sees it while recording: every now_ns() is logged.
class RecordingClock final : public rt::Clock {
 public:
  RecordingClock(rt::Clock& inner, hal::flightlog::FlightRecorder& rec) : in_(inner), rec_(rec) {}
  std::int64_t now_ns() const override {
    const std::int64_t t = in_.now_ns();
    (void)rec_.log_record(to_u16(AppRecordType::kAppClock), t, nullptr, 0);
    return t;
  }
  void sleep_until_ns(std::int64_t t_ns) override { in_.sleep_until_ns(t_ns); }

 private:
  rt::Clock& in_;
  hal::flightlog::FlightRecorder& rec_;
};

class AppRecorder {
 public:
  explicit AppRecorder(const RecorderConfigFile& rc);  // allocates the ring (init time)
  ~AppRecorder() { (void)close(); }                     // flushes what is left (shutdown)
  AppRecorder(const AppRecorder&) = delete;
  AppRecorder& operator=(const AppRecorder&) = delete;

  // Returns a copy of `hal` whose devices are the recording decorators around the given ones
  // (null devices stay null) and whose clock is a RecordingClock (the cost clock, if one was
  // given, is not recorded). Call once, before the Application binds the HAL.
  AppHal wrap(const AppHal& hal);
  std::uint32_t hal_flags() const { return hal_flags_; }

  // Creates the directory and numbers the first file (FlightRecorder::open), then starts the
  // writer thread. session_id: any (0: the clock's time at open).
  bool open(std::uint64_t session_id, std::string& err);
  bool is_open() const { return rec_.is_open(); }

  // Producer side (the tasks).
  void log_output(std::uint16_t type, std::int64_t t_ns, const std::uint8_t* p, std::size_t n) {
    (void)rec_.log_record(type, t_ns, p, n);
  }
  // The configuration record again at the start of every rotated file (init time).
  void set_file_preamble(std::uint16_t type, std::int64_t t_ns, const std::uint8_t* p, std::size_t n) {
    (void)rec_.set_file_preamble(type, t_ns, p, n);
  }
  // Recorder task (loop thread, producer side): logs the drop count when it grew and wakes the
  // writer. Never blocks.
  void handover();
  // Stops the writer, flushes everything and closes the file (shutdown).
  hal::flightlog::LogStatus close();
  // Called on the writer thread after every chunk it wrote (diagnostics and tests: a slow hook
  // stands for a slow disk). Set before open().
  void set_write_hook(void (*fn)(void*), void* ctx) {
    write_hook_ = fn;
    write_hook_ctx_ = ctx;
  }
  std::uint64_t writer_wakeups() const { return wakeups_.load(std::memory_order_relaxed); }

  hal::flightlog::RecorderStats stats() const { return rec_.stats(); }
  const char* current_path() const { return rec_.current_path(); }
  const RecorderConfigFile& config() const { return rc_; }
  void set_frame_colour(bool on) { colour_ = on; }

 private:
  RecorderConfigFile rc_;
  std::unique_ptr<std::uint8_t[]> ring_;
  std::size_t ring_bytes_;
  hal::flightlog::FlightRecorder rec_;
  std::unique_ptr<hal::flightlog::RecordingCamera> cam_;
  std::unique_ptr<hal::flightlog::RecordingFcuLink> link_, gcs_link_;
  std::unique_ptr<hal::flightlog::RecordingImu> imu_;
  std::unique_ptr<hal::flightlog::RecordingRangefinder> range_;
  std::unique_ptr<RecordingClock> clock_;
  const rt::Clock* inner_clock_ = nullptr;
  std::uint32_t hal_flags_ = 0;
  bool colour_ = false;
  std::uint64_t drops_logged_ = 0;
  // writer thread
  hal::flightlog::FlushResult flush_chunk();  // at most flush_kib (flush_us without sync)
  void writer_main();
  std::thread writer_;
  std::mutex m_;
  std::condition_variable cv_;
  std::atomic<bool> pending_{false}, stop_{false};
  std::atomic<std::uint64_t> wakeups_{0};
  void (*write_hook_)(void*) = nullptr;
  void* write_hook_ctx_ = nullptr;
};

}  // namespace kestrel::app
