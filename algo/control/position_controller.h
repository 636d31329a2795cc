// Position controller of the target-following loop (paper eq. 15, Theorem 2):
//   a^v = (1/lambda) ((k1 + k2) eps_dot^v + k1 k2 (eps^v - eps_d^v)),  lambda = 1/h,
// a^v being the commanded horizontal acceleration of the vehicle in the virtual frame.
// Sign convention: the paper's virtual-frame relation is eps_ddot^v = -lambda a^v (the line of
// sight moves opposite to the vehicle's acceleration), so the closed loop is
// e'' + (k1+k2) e' + k1 k2 e = 0 with e = eps^v - eps_d^v. Example (default 45-deg mount,
// virtual x = vehicle right, virtual y = vehicle BACK): a target further ahead than desired
// has e_y < 0, so a_y^v < 0, i.e. the vehicle accelerates forward.
// Saturation, cascade form: eq. (15) equals a^v = ((k1+k2)/lambda) (eps_dot - r_d) with the
// line-of-sight rate demand r_d = -(k1 k2/(k1+k2)) (eps - eps_d); r_d/lambda (the closing
// speed) is clamped to closing_speed_max, which leaves eq. (15) unchanged when unsaturated
// and keeps a saturated loop from winding up and overshooting (a plain clamp of eq. 15
// limit-cycles for large k1 k2 and large errors). a^v is rotated to NED by
// a^n = R_n^v a^v = Rz(yaw) R_h^v a^v (horizontal; z is the height controller's), then
// |a_h| <= accel_max, and near |v_h| = vel_max the outward component is removed and
// over-speed is braked (v_h: the vehicle's measured velocity if given, otherwise the
// integrated command). Velocity output: v_sp = v + autopilot_vel_tau * a (v measured, else
// the integrated command), clamped to vel_max. No allocation.
#pragma once
#include <Eigen/Core>

#include "algo/control/follow_params.h"

namespace kestrel::algo {

struct PositionOutput {
  Eigen::Vector2f a_v = Eigen::Vector2f::Zero();        // eq. (15), before saturation
  Eigen::Vector3f accel_ned = Eigen::Vector3f::Zero();  // saturated, z = 0
  Eigen::Vector3f vel_ned = Eigen::Vector3f::Zero();    // velocity setpoint, z = 0
  bool accel_saturated = false;
  bool vel_limited = false;
};

// eq. (15) alone (x, y components in the virtual frame), no saturation.
Eigen::Vector2f position_law(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v,
                             const Eigen::Vector2f& eps_d_v, float lambda, float k1, float k2);
// eq. (15) in cascade form with the closing-speed limit (identical to position_law() while
// h k1 k2/(k1+k2) |eps - eps_d| <= closing_speed_max).
Eigen::Vector2f position_law_limited(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v,
                                     const Eigen::Vector2f& eps_d_v, float lambda, float k1, float k2,
                                     float closing_speed_max_mps);

class PositionController {
 public:
  void set_params(const PositionParams& p) { p_ = p; }
  // Restart the velocity integrator at v0 (the vehicle's velocity, or zero when unknown).
  void reset(const Eigen::Vector3f& v0_ned);
  // One step. vel_meas_ned: nullptr if the vehicle's velocity is unknown. dt_s >= 0.
  // a_ff_v: feedforward acceleration (virtual frame) added to eq. (15) before saturation.
  void step(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v, float lambda,
            const Eigen::Matrix3f& r_nv, const Eigen::Vector3f* vel_meas_ned, float dt_s,
            PositionOutput& out, const Eigen::Vector2f& a_ff_v = Eigen::Vector2f::Zero());
  const Eigen::Vector3f& velocity_estimate() const { return v_int_; }

 private:
  PositionParams p_;
  Eigen::Vector3f v_int_ = Eigen::Vector3f::Zero();
};

}  // namespace kestrel::algo
