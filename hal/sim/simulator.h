// Simulator: the closed-loop host simulation's world side (hal/sim). Owns the world, the
// camera renderer, the vehicle model, the simulated PX4-like FCU and the UART between it and
// Kestrel, the fault schedule and the ground truth. Time is virtual: SimClock implements
// rt::Clock and its sleep_until_ns(t) advances the whole world to t (fixed physics steps,
// frames rendered at their capture instants), so Kestrel's own executive schedule drives the
// simulation; a run is deterministic per seed and as fast as the CPU allows. Rendering and the
// FCU's work happen inside sleep_until_ns, i.e. outside Kestrel's task budgets.
// SimCamera implements hal::Camera (newest frame, capture latency, timestamp jitter, drops and
// stalls). Capacity: kFrameSlots frames in flight, kMaxFaults fault windows. init() allocates
// (texture, frame slots); advance_to() and grab() do not.
#pragma once
#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "hal/interfaces/camera.h"
#include "hal/mavlink/messages.h"
#include "hal/sim/renderer.h"
#include "hal/sim/sim_fcu.h"
#include "hal/sim/sim_uart.h"
#include "hal/sim/vehicle.h"
#include "hal/sim/world.h"
#include "rtos_shim/clock/clock.h"
#include "rtos_shim/containers/static_vector.h"

namespace kestrel::hal::sim {

constexpr std::size_t kMaxFaults = 32;
constexpr std::size_t kFrameSlots = 4;
constexpr std::size_t kMaxDesignations = 8;

enum class FaultKind : std::uint8_t {
  kCameraDrop,       // value: probability a frame is dropped
  kCameraStall,      // no frames at all
  kAttitudeStale,    // ATTITUDE_QUATERNION repeats its last sample
  kImuStale,         // HIGHRES_IMU repeats its last sample
  kRangeOutliers,    // value: outlier probability per reading
  kRangeDropout,     // value: dropout probability per reading
  kUartLoss,         // value: byte loss probability (both directions)
  kUartCorrupt,      // value: byte corruption probability (both directions)
  kHeartbeatLoss,    // the FCU sends no HEARTBEAT
  kTelemetryLoss,    // the FCU sends nothing at all
  kTargetOcclusion,  // target (index `target`, -1: the followed one) is not drawn
  kExposure,         // value: gain multiplier (exposure change)
};
constexpr std::size_t kFaultKinds = 12;
const char* to_string(FaultKind k);

struct FaultWindow {
  FaultKind kind = FaultKind::kCameraDrop;
  double start_s = 0, duration_s = 0;
  double value = 1.0;
  int target = -1;
};

// The simulated ground-station operator designating a target (scenario `designate:`): at t_s
// the FCU relays to Kestrel's camera component, as a ground station's COMMAND_LONG would come
// (system 255), MAV_CMD_CAMERA_TRACK_RECTANGLE around the target's image box or
// MAV_CMD_CAMERA_TRACK_POINT at its centre, in fractions 0..1 of the last captured frame (what
// the operator sees). A target not in the image then is not designated (counted as skipped).
// Kestrel gets only those bytes: nothing of the truth reaches its modules otherwise.
enum class DesignateAs : std::uint8_t { kRectangle, kPoint };
struct Designation {
  double t_s = 0;
  int target = -1;  // target index; -1: the followed one
  DesignateAs as = DesignateAs::kRectangle;
};

// The command the operator sends for target truth `tt` (normalized image box and centre) on
// camera `cam`: to system target_sysid, component camera_compid. false (out untouched) when
// the target is not in front of the camera, its centre not in the image, or it is not drawn.
struct TargetTruth;
bool designation_command(DesignateAs as, const TargetTruth& tt, const algo::CameraModel& cam, std::uint8_t target_sysid,
                         std::uint8_t camera_compid, mavlink::CommandLong& out);

struct SimCameraConfig {
  algo::CameraIntrinsics intrinsics = algo::intrinsics_from_hfov(640, 480, 70);
  CameraMount mount{};
  double fps = 30;
  double latency_s = 0.015;       // capture -> available to grab()
  double jitter_s = 0.0005;       // Gaussian noise on the reported capture time
  double noise_sigma = 2.0;       // grey levels
  double exposure_amp = 0.0;      // slow exposure drift: gain = 1 + amp sin(2 pi t / period)
  double exposure_period_s = 20;
  bool motion_blur = false;       // blur along the dominant image motion (allocates in OpenCV)
  bool antialias = false;         // objects with coverage-weighted edges (RenderOptions::antialias)
  double exposure_time_s = 0.008; // for the blur length
};

struct SimConfig {
  std::uint64_t seed = 1;
  double physics_dt_s = 0.001;
  WorldConfig world;
  VehicleParams vehicle;
  Eigen::Vector3d start_pos_ned = Eigen::Vector3d(0, 0, -15);
  double start_yaw_rad = 0;
  SimFcuConfig fcu;
  double uart_latency_s = 0.002;
  std::uint32_t uart_baud = 921600;
  UartFaults uart_faults{};  // base rates (fault windows add to them)
  SimCameraConfig camera;
  bool colour = false;  // render BGR as well (annotated video)
  rt::StaticVector<FaultWindow, kMaxFaults> faults;
  rt::StaticVector<Designation, kMaxDesignations> designations;  // in time order
};

// Ground truth of one rendered frame.
struct TargetTruth {
  Eigen::Vector3d centre_ned = Eigen::Vector3d::Zero();  // box centre (mid height)
  Eigen::Vector2d vel_ne = Eigen::Vector2d::Zero();
  double heading_rad = 0;
  Eigen::Vector2d eps_c = Eigen::Vector2d::Zero();  // normalized image coordinates (undistorted)
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  Eigen::Vector2d box_min = Eigen::Vector2d::Zero(), box_max = Eigen::Vector2d::Zero();  // normalized
  bool in_front = false, in_image = false;
  double visible = 0;  // fraction not occluded
  bool drawn = true;   // false while an occlusion fault hides it
  bool moving = false;
};

struct FrameTruth {
  std::uint64_t counter = 0;
  std::int64_t t_capture_ns = 0;
  Eigen::Vector3d p_ned = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ned = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();
  std::array<TargetTruth, kMaxTargets> targets{};
  std::size_t n_targets = 0;
  bool dropped = false;  // a drop/stall fault ate this frame
};

class Simulator;

class SimClock final : public rt::Clock {
 public:
  explicit SimClock(Simulator& s) : sim_(s) {}
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t t_ns) override;

 private:
  Simulator& sim_;
};

class SimCamera final : public Camera {
 public:
  explicit SimCamera(Simulator& s) : sim_(s) {}
  CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) override;
  CameraInfo info() const override;
  const char* last_error() const override { return "simulated camera: no error"; }
  std::uint64_t delivered() const { return delivered_; }

 private:
  Simulator& sim_;
  std::uint64_t last_counter_ = 0;
  std::uint64_t delivered_ = 0;
};

struct SimStats {
  std::uint64_t physics_steps = 0;
  std::uint64_t frames_rendered = 0;
  std::uint64_t frames_dropped = 0;
  std::array<std::uint32_t, kFaultKinds> fault_activations{};
  std::uint32_t designations_sent = 0, designations_skipped = 0;
};

// Called after every frame capture (rendered or dropped), outside Kestrel's tasks.
using FrameObserver = void (*)(void* ctx, const FrameTruth& truth, const Renderer& r);

class Simulator {
 public:
  Simulator() : clock_(*this), camera_(*this) {}
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Builds everything (allocates). false + reason on a bad configuration.
  bool init(const SimConfig& cfg, const char** why);
  // Advances physics, FCU, targets, faults and rendering to t_ns (never backwards).
  void advance_to(std::int64_t t_ns);
  // Clock time: the physics time, or the last advance_to target if later (< one step ahead).
  std::int64_t now_ns() const { return t_ns_ > t_req_ ? t_ns_ : t_req_; }

  SimClock& clock() { return clock_; }
  SimCamera& camera() { return camera_; }
  FcuLink& companion_link() { return uart_.companion(); }
  SimUart& uart() { return uart_; }
  const World& world() const { return world_; }
  const VehicleModel& vehicle() const { return vehicle_; }
  SimFcu& fcu() { return fcu_; }
  const Renderer& renderer() const { return renderer_; }
  const SimConfig& config() const { return cfg_; }
  const SimStats& stats() const { return stats_; }
  const FrameTruth& last_truth() const { return truth_; }
  bool fault_active(FaultKind k) const { return active_[static_cast<std::size_t>(k)]; }
  void set_frame_observer(FrameObserver f, void* ctx) {
    observer_ = f;
    observer_ctx_ = ctx;
  }
  // Truth for the current state (used by tests and the stand-in follower).
  void compute_truth(FrameTruth& out) const;

 private:
  friend class SimCamera;
  struct Slot {
    cv::Mat grey;
    std::int64_t t_stamp_ns = 0;
    std::int64_t available_ns = 0;
    std::uint64_t counter = 0;
    bool valid = false;
  };
  void physics_step();
  void capture();
  void update_faults();
  void operator_actions();

  SimConfig cfg_;
  SimClock clock_;
  SimCamera camera_;
  World world_;
  Renderer renderer_;
  VehicleModel vehicle_;
  SimFcu fcu_;
  SimUart uart_;
  SimRng cam_rng_;
  std::array<Slot, kFrameSlots> slots_{};
  std::uint64_t frame_counter_ = 0;
  std::int64_t t_ns_ = 0;    // physics time (whole steps)
  std::int64_t t_req_ = 0;   // last time asked for by advance_to (clock time)
  std::int64_t dt_ns_ = 1'000'000;
  std::int64_t frame_period_ns_ = 33'333'333;
  std::int64_t next_frame_ns_ = 0;
  std::array<bool, kFaultKinds> active_{};
  std::array<double, kFaultKinds> fault_value_{};
  int occluded_target_ = -1;
  std::size_t next_designation_ = 0;
  FrameTruth truth_{};
  SimStats stats_{};
  FrameObserver observer_ = nullptr;
  void* observer_ctx_ = nullptr;
};

}  // namespace kestrel::hal::sim
