// Heading controller (paper eqs. 16-19): the desired attitude R_d = (r1 r2 r3) has
// r1 = (I - e3 e3') p_dot_t / |(I - e3 e3') p_dot_t| (the target's horizontal ground velocity),
// r3 = e3 and r2 = e3 x r1 (the paper prints r1 x e3, which would make R_d left-handed; with
// r2 = e3 x r1 the frame is right-handed, x along the target's course, z down). The desired
// yaw is psi_d = atan2(r1_E, r1_N). It follows the target's course only while the filtered
// target ground speed is above speed_on (and down to speed_off: hysteresis); otherwise psi_d
// is held. Outputs: yaw rate = clamp(k_yaw wrap(psi_d - psi), +-yaw_rate_max) and a yaw
// setpoint slewed towards psi_d at no more than yaw_rate_max. The target's ground velocity is
// estimated from vision as v_t^n = v_c^n + R_n^v (h eps_dot^v + psi_dot h e3 x eps^v) (the last
// term undoes the rotation of the virtual frame with yaw), low-passed. No allocation.
#pragma once

#include <Eigen/Core>

#include "algo/control/follow_params.h"

namespace kestrel::algo {

struct HeadingOutput {
  float yaw_desired_rad = 0;  // psi_d from eqs. 16-19 (or held)
  float yaw_sp_rad = 0;       // slew-limited yaw setpoint
  float yaw_rate_sp_rps = 0;  // rate-limited yaw-rate command
  bool course_valid = false;  // psi_d currently follows the target's course
  Eigen::Vector2f v_target_ned = Eigen::Vector2f::Zero();  // filtered ground velocity (N, E)
};

// Wrap an angle to (-pi, pi].
float wrap_pi(float a);

// eqs. (16)-(19): R_d from a ground velocity; returns false (R_d untouched) if |v_h| ~ 0.
bool desired_attitude(const Eigen::Vector3f& v_target_ned, Eigen::Matrix3f& r_d);

class HeadingController {
 public:
  void set_params(const HeadingParams& p) { p_ = p; }
  void reset(float yaw_now_rad);
  // v_target_raw_ned: unfiltered target ground velocity (z ignored).
  void step(const Eigen::Vector3f& v_target_raw_ned, float yaw_now_rad, float dt_s, HeadingOutput& out);
  // Heading held (HeadingParams::hold_coasting): yaw rate 0, yaw setpoint the current yaw, the
  // last desired yaw, course flag and filtered target velocity reported unchanged.
  void hold(float yaw_now_rad, HeadingOutput& out) const;

 private:
  HeadingParams p_;
  Eigen::Vector2f v_f_ = Eigen::Vector2f::Zero();
  bool have_v_ = false;
  bool course_ = false;
  float yaw_d_ = 0;
  float yaw_course_ = 0;  // psi_d from the course alone (held while slow)
  float yaw_sp_ = 0;
};

}  // namespace kestrel::algo
