// Application: Kestrel's composition root. It owns the vision pipeline (front end, tracker,
// selection), the follow controller and the FCU protocol, binds them to a HAL (real Linux
// drivers on the board, fakes in kestrel-sim, recorded data in kestrel-replay) and runs them
// from ONE static task table under the cyclic executive (rtos_shim/executive):
//
//   task      rate    phase  budget   does
//   fcu_rx    120 Hz  0      500 us   drain the UART, parse MAVLink, ground commands
//   vision     30 Hz  0     6000 us   grab the newest frame, front end, tracker, selection
//   control    30 Hz  1      300 us   follow state machine, eqs. 13-19, height PID -> setpoint
//   fcu_tx     30 Hz  1      300 us   setpoint, heartbeat, stream requests, telemetry (10 Hz)
//   recorder   10 Hz  3     1000 us   flush logs (.tlog, flight recorder) through the HAL hook
//   health      1 Hz  2      200 us   staleness checks, counters, STATUSTEXT on state changes
//
// Minor frame 8333 us (120 Hz), major frame 120 minor frames (1 s); feasible() is asserted at
// compile time. Late frames are skipped, never burst (see executive.h). The Application is
// large (frame buffer, feature and track arrays): construct it once at start-up (one `new`,
// or static storage); after init() nothing the tasks call allocates.
//
// Safety: the controller holds (zero velocity, zero yaw rate) in the same cycle on a lost
// target, a stale/NaN attitude or height, and the executive keeps sending those holds; FCU loss
// disengages following (reported); dry_run never sends a setpoint.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "algo/control/follow_controller.h"
#include "app/core/app_config.h"
#include "app/core/app_params.h"
#include "app/core/app_recorder.h"
#include "app/core/vision_pipeline.h"
#include "hal/interfaces/camera.h"
#include "hal/interfaces/fcu_link.h"
#include "hal/interfaces/imu.h"
#include "hal/interfaces/rangefinder.h"
#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/fcu_sensors.h"
#include "hal/mavlink/gcs_protocol.h"
#include "hal/mavlink/mode_manager.h"
#include "rtos_shim/clock/clock.h"
#include "rtos_shim/executive/executive.h"

namespace kestrel::app {

constexpr std::uint32_t kMinorUs = 8333;
constexpr int kMaxFrameW = 1280, kMaxFrameH = 720;

// What the health task hands to AppHal::on_health once a second (e.g. for a service watchdog).
struct HealthReport {
  bool progressed = false;  // the vision and the control task have both run since the last report
  algo::FollowState state = algo::FollowState::kIdle;
  algo::SetpointReason reason = algo::SetpointReason::kNotInitialized;
  std::uint64_t frames = 0;  // frames processed so far
};

struct AppHal {
  hal::Camera* camera = nullptr;
  hal::FcuLink* fcu_link = nullptr;
  hal::FcuLink* gcs_link = nullptr;       // a ground station over UDP (gcs.udp); nullptr: none
  rt::Clock* clock = nullptr;             // schedules the tasks (POSIX on the board, virtual in sim)
  rt::Clock* cost_clock = nullptr;        // measures task cost (default: clock)
  hal::Imu* imu = nullptr;                // nullptr: attitude from the FCU (ATTITUDE_QUATERNION)
  hal::Rangefinder* rangefinder = nullptr;  // nullptr: DISTANCE_SENSOR from the FCU
  hal::mavlink::TlogWriter* tlog = nullptr;
  std::int64_t tlog_epoch_offset_us = 0;  // clock -> Unix time for .tlog stamps (UTC microseconds)
  std::int64_t (*profile_now_ns)() = nullptr;  // per-stage profiling clock (optional)
  // Platform hooks, called from the task table: on_fcu_rx from fcu_rx (e.g. poll a serial
  // rangefinder), on_recorder from recorder (flush logs). Bounded work only.
  void (*on_fcu_rx)(void* ctx) = nullptr;
  void (*on_recorder)(void* ctx) = nullptr;
  // Called from the health task (1 Hz) with hook_ctx. Bounded, non-blocking work only.
  void (*on_health)(void* ctx, const HealthReport& r) = nullptr;
  void* hook_ctx = nullptr;
  // Called on the recorder's writer thread (not the loop) after every chunk it wrote (tests: a
  // slow hook stands for a slow disk). Optional.
  void (*on_recorder_write)(void* ctx) = nullptr;
  // Called on the parameter writer's thread (not the loop) before it writes gcs.params_file
  // (tests: a slow hook stands for a slow disk). Optional.
  void (*on_params_write)(void* ctx) = nullptr;
  // Key outputs as app records (app_recorder.h layouts: kAppVision after every processed frame,
  // kAppSetpoint after every control step), e.g. for log replay to compare with the recording.
  // Called from the tasks with a buffer that lives for the call only. Optional.
  void (*on_output)(void* ctx, std::uint16_t type, std::int64_t t_ns, const std::uint8_t* p, std::size_t n) = nullptr;
  void* output_ctx = nullptr;
};

// Counters of what was rejected and why (health task reports changes).
struct AppCounters {
  std::uint64_t frames = 0;            // frames processed
  std::uint64_t camera_no_frame = 0;   // vision task found no new frame
  std::uint64_t camera_errors = 0;     // grab failed (kError / kTimeout / kBufferTooSmall)
  std::uint64_t camera_end = 0;        // end of stream
  std::uint64_t frontend_rejects = 0;  // frames with no estimate (any FrontendStatus but kOk)
  std::uint64_t setpoints = 0;         // setpoints handed to the FCU layer (incl. dry run)
  std::uint64_t holds = 0;             // of which holds
  std::uint64_t commands = 0;          // ground commands handled
  std::uint64_t fcu_losses = 0;
};

class Application {
 public:
  // Binds the HAL (a null fcu_link means "no FCU": nothing is sent; a null clock is an error
  // reported by init()).
  Application(const AppConfig& cfg, const AppHal& hal);
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  // Loads the camera model, checks the camera's frame size against it, initializes every
  // module. false + a message that names what is wrong. Call once, before the executive runs.
  bool init(std::string& err);
  bool initialized() const { return initialized_; }

  rt::Executive& executive() { return exec_; }
  static constexpr std::size_t kTaskCount = 6;
  static const std::array<rt::TaskSpec, kTaskCount>& task_table();

  // Start / stop following, as the ground command does. A request from outside the task table
  // (any thread): the next fcu_rx run takes it at its own clock read and logs it as an input
  // (kAppRequest), so that a replay makes it at the same point. The last request before that
  // run wins. t_ns is not used (the task's time is).
  void engage(std::int64_t t_ns);
  void disengage(std::int64_t t_ns);

  // Observation (sim reports, replay outputs, annotated video).
  const VisionOutput& vision() const { return vision_.output(); }
  const VisionPipeline& pipeline() const { return vision_; }
  const algo::FrontendDebug& frontend_debug() const { return debug_; }
  const algo::Setpoint& setpoint() const { return follow_.setpoint(); }
  const algo::FollowStatus& follow_status() const { return follow_.status(); }
  // The controller's parameters as init() gave them (control.* plus what the calibration sets).
  const algo::FollowParams& follow_params() const { return follow_.params(); }
  const hal::mavlink::FcuProtocol& fcu() const { return fcu_; }
  const hal::mavlink::ModeManager& mode_manager() const { return mode_; }
  const hal::mavlink::GcsProtocol& gcs() const { return gcs_; }
  const TunableParams& tunables() const { return params_; }
  const AppCounters& counters() const { return counters_; }
  const hal::FrameView& last_frame() const { return frame_.view(); }
  std::uint64_t vision_frame_seq() const { return counters_.frames; }
  const AppConfig& config() const { return cfg_; }

  // Flight recorder (cfg.recorder.enabled): null when off. stop_recording() flushes every
  // committed record and closes the file (shutdown; not from a task).
  const AppRecorder* recorder() const { return recorder_.get(); }
  hal::flightlog::LogStatus stop_recording();

 private:
  static void task_fcu_rx(void* self, const rt::TaskTick& t);
  static void task_vision(void* self, const rt::TaskTick& t);
  static void task_control(void* self, const rt::TaskTick& t);
  static void task_fcu_tx(void* self, const rt::TaskTick& t);
  static void task_health(void* self, const rt::TaskTick& t);
  static void task_recorder(void* self, const rt::TaskTick& t);

  void handle_commands(std::int64_t now);
  std::uint32_t track_in_box(float x0, float y0, float x1, float y1) const;
  algo::Attitude attitude_now() const;
  algo::HeightSample height_now() const;
  bool send_setpoint(const algo::Setpoint& sp);  // true: a setpoint went out
  void publish_telemetry();
  void emit(AppRecordType type, std::int64_t t_ns, std::size_t n);
  rt::Clock& clock() { return *hal_.clock; }

  AppConfig cfg_;
  std::unique_ptr<AppRecorder> recorder_;  // before hal_: hal_ binds its decorators
  AppHal hal_{};
  hal::mavlink::FcuProtocol fcu_;
  hal::mavlink::ModeManager mode_;
  hal::mavlink::GcsProtocol gcs_;
  TunableParams params_;                    // gains a GCS may tune (PARAM_SET), applied in control
  hal::mavlink::ParamServer param_server_;  // ... served by gcs_ at the camera component
  ParamFileWriter param_writer_;            // ... and persisted off the loop (gcs.params_file)
  hal::mavlink::FcuImuSource fcu_imu_;
  hal::mavlink::FcuRangefinder fcu_range_;
  VisionPipeline vision_;
  algo::FollowController follow_;
  hal::StaticFrameBuffer<kMaxFrameW, kMaxFrameH, true> frame_;
  cv::Mat bgr_;  // appearance frame for re-identification (allocated at init)
  algo::FrontendDebug debug_;
  algo::SelectCommand pending_select_{};
  std::atomic<std::uint8_t> request_{kAppRequestNone};  // engage()/disengage(), taken by fcu_rx
  rt::Executive exec_;
  AppCounters counters_;
  AppCounters reported_;  // counters at the last health report
  std::uint32_t telemetry_div_ = 0;
  bool was_fcu_alive_ = false;
  // Runs of the vision and control tasks, and their values at the last health report: the
  // health task reports progress only if both moved (a stalled or starved loop is not alive).
  std::uint64_t vision_runs_ = 0, control_runs_ = 0, vision_runs_seen_ = 0, control_runs_seen_ = 0;
  algo::FollowState last_state_ = algo::FollowState::kIdle;
  std::uint32_t reported_refusals_ = 0;      // FcuStats::commands_refused at the last report
  std::uint32_t reported_sig_refusals_ = 0;  // FcuStats::frames_refused_signing at the last report
  void report_refusals();
  // Recent attitude samples (fcu_rx), so that a frame's line of sight is rotated with the
  // attitude at the frame's capture time, not the (later) one at processing/control time: at
  // 1 rad/s of pitch rate, 30 ms of camera + processing latency is a 0.03 rad LOS error that the
  // controller's derivative term turns into a limit cycle.
  static constexpr std::size_t kAttHistory = 32;
  std::array<algo::Attitude, kAttHistory> att_hist_{};
  std::size_t att_hist_n_ = 0, att_hist_next_ = 0;
  void record_attitude();
  algo::Attitude attitude_at(std::int64_t t_ns) const;
  bool initialized_ = false;
  std::array<std::uint8_t, kMaxVisionRecordBytes> out_buf_{};
};

}  // namespace kestrel::app
