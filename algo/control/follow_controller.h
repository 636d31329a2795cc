// Target-following controller (paper "Target-Following Controller", Fig. 1): the explicit
// follow state machine idle -> acquire -> follow -> lost -> (re-acquire -> follow | timeout ->
// hold) around the virtual-frame geometry (eqs. 13-14, virtual_frame.h), the position law
// (eq. 15, position_controller.h), the heading law (eqs. 16-19, heading_controller.h) and the
// height PID (height_controller.h). One call per control cycle: step(target, attitude,
// height, [vehicle velocity], t_ns) -> Setpoint. Every input is validated each cycle: a missing
// target, a NaN anywhere, an attitude older than attitude_max_age_s or a rangefinder without
// an accepted reading for height_max_age_s gives a HOLD setpoint (zero accel, zero velocity,
// zero yaw rate) in that same cycle, never a NaN. Every emitted command is finite and within
// the configured limits. Time comes in as an argument; the target's image position is
// propagated from the track list's time to t_ns with its rate. No allocation after init, no
// capacity limits (one target).
// The behaviours beyond the paper are stages of their own, composed by step() in this order:
// the target-velocity observer (target_velocity_observer.h: eq. (14)'s rate and the filtered
// relative position), the rotating-eps_d feedforward (eps_d_feedforward.h) into the position
// law, and the fly-on after a loss (lost_continue.h). The ride-through of a coasting target is
// the state machine's own rule (coast_s).
#pragma once
#include <cstdint>

#include <Eigen/Core>

#include "algo/control/eps_d_feedforward.h"
#include "algo/control/follow_params.h"
#include "algo/control/heading_controller.h"
#include "algo/control/height_controller.h"
#include "algo/control/lost_continue.h"
#include "algo/control/position_controller.h"
#include "algo/control/setpoint.h"
#include "algo/control/target_velocity_observer.h"
#include "algo/control/virtual_frame.h"
#include "algo/types/types.h"

namespace kestrel::algo {

enum class ControlStatus : std::uint8_t { kOk = 0, kInvalidArgument };

// The vehicle's NED velocity from the FCU (e.g. LOCAL_POSITION_NED). Optional input; not in
// algo/types/types.h. Without it the controller uses its own integrated command.
struct VelocitySample {
  Eigen::Vector3f vel_ned = Eigen::Vector3f::Zero();
  std::int64_t t_ns = 0;
  bool valid = false;
};

// The selected target this cycle: track == nullptr when none is selected.
struct TargetInput {
  const TrackReport* track = nullptr;
  std::int64_t t_ns = 0;  // time of the track list the report comes from
};

// Diagnostics of the last step (for telemetry and tests).
struct FollowStatus {
  FollowState state = FollowState::kIdle;
  SetpointReason reason = SetpointReason::kNotInitialized;
  std::int64_t state_since_ns = 0;
  std::uint32_t target_id = 0;
  Eigen::Vector2f eps_v = Eigen::Vector2f::Zero();      // eq. (13)
  Eigen::Vector2f eps_dot_v = Eigen::Vector2f::Zero();  // eq. (14)
  Eigen::Vector2f eps_err = Eigen::Vector2f::Zero();    // eps^v - eps_d^v
  float height_m = 0;
  float lambda = 0;
  float yaw_rad = 0;
  float yaw_desired_rad = 0;
  bool course_valid = false;
  Eigen::Vector2f v_target_ned = Eigen::Vector2f::Zero();
  bool accel_saturated = false;
  bool vel_limited = false;
  HeightSampleStatus height_sample = HeightSampleStatus::kInvalid;
  bool coasting = false;            // following a coasting (predicted, not good) target
  float coast_age_s = 0;            // age of its last measurement
  std::uint32_t coasts = 0;         // follow cycles spent coasting
  std::uint32_t losses = 0;         // follow -> lost transitions
  std::uint32_t reacquisitions = 0; // lost -> follow transitions
};

class FollowController {
 public:
  ControlStatus init(const FollowParams& p);
  // New gains and limits between two steps (parameters tuned in flight), keeping the state
  // machine and the filters; the same checks as init(). kInvalidArgument: nothing changed.
  ControlStatus retune(const FollowParams& p);
  const FollowParams& params() const { return p_; }
  void engage(std::int64_t t_ns);     // idle/hold -> acquire
  void disengage(std::int64_t t_ns);  // any -> idle
  const Setpoint& step(const TargetInput& target, const Attitude& att, const HeightSample& height,
                       const VelocitySample* vel, std::int64_t t_ns);
  const Setpoint& setpoint() const { return sp_; }
  const FollowStatus& status() const { return st_; }
  FollowState state() const { return st_.state; }

 private:
  ControlStatus set_params(const FollowParams& p);  // checks, then takes p (no reset)
  void enter(FollowState s, std::int64_t t_ns);
  const Setpoint& hold(SetpointReason r, std::int64_t t_ns);
  // In lost: continue at the target's last velocity (lost_continue_s) or hold.
  const Setpoint& lost_command(SetpointReason r, std::int64_t t_ns);
  bool finite_and_bounded(const Setpoint& s) const;
  // A ground-relative image velocity (normalized/s) at the camera LOS eps_c, mapped to the
  // ground (NED, m/s) at height h with the camera rotation taken as zero; false if not finite
  // or faster than fd_seed_max_mps.
  bool ground_velocity(const Eigen::Vector2f& eps_c, const Eigen::Vector2f& vel_c, float h,
                       Eigen::Vector2f& vg_ne) const;

  FollowParams p_;
  bool init_ = false;
  Eigen::Matrix3f r_hv_ = Eigen::Matrix3f::Identity();
  PositionController pos_;
  HeadingController head_;
  HeightController height_;
  VirtualGeometry geo_;
  bool geo_ok_ = false;
  Setpoint sp_;
  FollowStatus st_;
  std::int64_t t_last_ = 0;
  bool have_t_ = false;
  bool fresh_entry_ = true;  // reset loops on the next follow step
  float yaw_rate_ff_ = 0.0f;  // last yaw-rate setpoint: psi_dot of the eps_d rotation feedforward
  // The stages beyond the paper, composed by step() (each in its own file).
  TargetVelocityObserver observer_;
  LostContinue lost_continue_;
};

}  // namespace kestrel::algo
