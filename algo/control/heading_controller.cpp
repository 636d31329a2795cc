#include "algo/control/heading_controller.h"

#include <cmath>
#include <numbers>

namespace kestrel::algo {

float wrap_pi(float a) {
  if (!std::isfinite(a)) return 0.0f;
  constexpr float kPi = std::numbers::pi_v<float>;
  a = std::fmod(a + kPi, 2.0f * kPi);
  if (a < 0) a += 2.0f * kPi;
  return a - kPi;
}

bool desired_attitude(const Eigen::Vector3f& v_target_ned, Eigen::Matrix3f& r_d) {
  const Eigen::Vector3f e3(0, 0, 1);
  const Eigen::Vector3f vh = v_target_ned - e3 * e3.dot(v_target_ned);  // (I - e3 e3') v
  const float n = vh.norm();
  if (!(n > 1e-6f)) return false;
  const Eigen::Vector3f r1 = vh / n;  // eq. (17)
  r_d.col(0) = r1;
  r_d.col(1) = e3.cross(r1);          // eq. (18), right-handed
  r_d.col(2) = e3;                    // eq. (19)
  return true;
}

void HeadingController::reset(float yaw_now_rad) {
  have_v_ = false;
  course_ = false;
  v_f_.setZero();
  yaw_d_ = wrap_pi(yaw_now_rad);
  yaw_course_ = yaw_d_;
  yaw_sp_ = yaw_d_;
}

void HeadingController::step(const Eigen::Vector3f& v_raw, float yaw_now, float dt_s, HeadingOutput& out) {
  if (v_raw.allFinite()) {
    if (!have_v_) {
      v_f_ = v_raw.head<2>();
      have_v_ = true;
    } else {
      const float a = dt_s / (p_.vel_tau_s + dt_s);
      v_f_ += a * (v_raw.head<2>() - v_f_);
    }
  }
  const float speed = v_f_.norm();
  if (course_ ? speed < p_.speed_off_mps : speed > p_.speed_on_mps) course_ = !course_;
  if (course_) {
    Eigen::Matrix3f r_d;
    if (desired_attitude(Eigen::Vector3f(v_f_.x(), v_f_.y(), 0.0f), r_d))
      yaw_course_ = std::atan2(r_d(1, 0), r_d(0, 0));
  }
  yaw_d_ = yaw_course_;
  const float err = wrap_pi(yaw_d_ - yaw_now);
  const float rmax = p_.yaw_rate_max_rps;
  out.yaw_rate_sp_rps = std::fmax(-rmax, std::fmin(rmax, p_.k_yaw * err));
  const float step = rmax * dt_s;
  yaw_sp_ = wrap_pi(yaw_sp_ + std::fmax(-step, std::fmin(step, wrap_pi(yaw_d_ - yaw_sp_))));
  out.yaw_sp_rad = yaw_sp_;
  out.yaw_desired_rad = yaw_d_;
  out.course_valid = course_;
  out.v_target_ned = v_f_;
}

void HeadingController::hold(float yaw_now_rad, HeadingOutput& out) const {
  out.yaw_desired_rad = yaw_d_;
  out.yaw_sp_rad = yaw_now_rad;
  out.yaw_rate_sp_rps = 0.0f;
  out.course_valid = course_;
  out.v_target_ned = v_f_;
}

}  // namespace kestrel::algo
