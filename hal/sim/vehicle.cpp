#include "hal/sim/vehicle.h"

#include <algorithm>
#include <cmath>

namespace kestrel::hal::sim {

double wrap_pi(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

double yaw_of(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

void VehicleModel::init(const VehicleParams& p, const VehicleState& s0, std::uint64_t seed) {
  p_ = p;
  s_ = s0;
  s_.q_nb.normalize();
  s_.thrust_n = p.mass_kg * kGravity;
  gust_.setZero();
  rng_.reseed(seed, 303);
}

double VehicleModel::yaw_rad() const { return yaw_of(s_.q_nb); }

void VehicleModel::step(const AccelCommand& cmd, double dt) {
  if (!(dt > 0)) return;
  const double mg = p_.mass_kg * kGravity;
  // Desired thrust direction: body -z along (g e3 - a_d), tilt-limited.
  Eigen::Vector3d a_d = cmd.accel_ned;
  if (!a_d.allFinite()) a_d.setZero();
  // m a = m g e3 - T R e3  =>  body z (down) must point along f = g e3 - a_d.
  Eigen::Vector3d f = Eigen::Vector3d(0, 0, kGravity) - a_d;
  if (f.z() < 0.2 * kGravity) f.z() = 0.2 * kGravity;  // never command upside-down
  Eigen::Vector3d zb = f.normalized();
  const double tilt = std::acos(std::clamp(zb.z(), -1.0, 1.0));
  if (tilt > p_.max_tilt_rad) {
    const Eigen::Vector2d h = zb.head<2>().normalized();
    zb = Eigen::Vector3d(h.x() * std::sin(p_.max_tilt_rad), h.y() * std::sin(p_.max_tilt_rad), std::cos(p_.max_tilt_rad));
  }
  // Desired heading: an absolute yaw plus a feed-forward rate (the FCU integrates yaw-rate
  // setpoints into its yaw setpoint, like PX4), or, for callers that drive the model with a
  // bare rate, the current yaw and that rate.
  const double yaw = yaw_rad();
  double yaw_d = cmd.use_yaw_rate ? yaw : cmd.yaw_rad;
  if (!std::isfinite(yaw_d)) yaw_d = yaw;
  const double yaw_ff = std::isfinite(cmd.yaw_rate_rad_s) ? cmd.yaw_rate_rad_s : 0.0;
  const Eigen::Vector3d xc(std::cos(yaw_d), std::sin(yaw_d), 0);
  Eigen::Vector3d yb = zb.cross(xc);
  if (yb.norm() < 1e-6) yb = Eigen::Vector3d(-std::sin(yaw_d), std::cos(yaw_d), 0);
  yb.normalize();
  const Eigen::Vector3d xb = yb.cross(zb);
  Eigen::Matrix3d Rd;
  Rd.col(0) = xb;
  Rd.col(1) = yb;
  Rd.col(2) = zb;
  const Eigen::Quaterniond qd(Rd);
  // Tilt-prioritized attitude control (PX4's AttitudeControl): the reduced attitude turns the
  // body z axis onto the desired one by the shortest rotation (no yaw), the yaw part of the
  // remaining rotation is applied with weight yaw_weight. Without this split, fast tilt changes
  // leak into yaw (the full quaternion error couples the axes) and the heading random-walks.
  const Eigen::Matrix3d Rc = s_.q_nb.toRotationMatrix();
  const Eigen::Vector3d ez = Rc.col(2);
  Eigen::Quaterniond qd_red = s_.q_nb;
  if (ez.dot(zb) > -0.999) qd_red = (Eigen::Quaterniond::FromTwoVectors(ez, zb) * s_.q_nb).normalized();
  Eigen::Quaterniond q_mix = qd_red.conjugate() * qd;
  if (q_mix.w() < 0) q_mix.coeffs() = -q_mix.coeffs();
  const double half_yaw = std::atan2(q_mix.z(), q_mix.w());  // q_mix is (nearly) about body z
  const double hw = p_.yaw_weight * half_yaw;
  const Eigen::Quaterniond q_yaw(std::cos(hw), 0, 0, std::sin(hw));
  const Eigen::Quaterniond q_target = (qd_red * q_yaw).normalized();
  Eigen::Quaterniond qe = s_.q_nb.conjugate() * q_target;
  if (qe.w() < 0) qe.coeffs() = -qe.coeffs();
  Eigen::Vector3d rate_cmd = 2.0 * p_.att_gain * qe.vec();
  // Yaw-rate feed-forward (about the world vertical, in body axes).
  rate_cmd += Rc.transpose() * Eigen::Vector3d(0, 0, yaw_ff);
  for (int i = 0; i < 2; ++i) rate_cmd[i] = std::clamp(rate_cmd[i], -p_.max_rate_rad_s, p_.max_rate_rad_s);
  rate_cmd[2] = std::clamp(rate_cmd[2], -p_.max_yaw_rate_rad_s, p_.max_yaw_rate_rad_s);
  s_.omega_b += (rate_cmd - s_.omega_b) * std::min(1.0, dt / p_.tau_rate_s);
  // Exact quaternion integration of a constant body rate over dt.
  const double wn = s_.omega_b.norm();
  if (wn > 1e-12) {
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(wn * dt, s_.omega_b / wn));
    s_.q_nb = (s_.q_nb * dq).normalized();
  }
  // Thrust magnitude: project the wanted force on the actual body axis.
  const Eigen::Matrix3d R = s_.q_nb.toRotationMatrix();
  const double cos_t = std::max(0.3, R.col(2).dot(f.normalized()));
  double T_cmd = p_.mass_kg * f.norm() * cos_t;
  T_cmd = std::clamp(T_cmd, p_.thrust_min_g * mg, p_.thrust_max_g * mg);
  s_.thrust_n += (T_cmd - s_.thrust_n) * std::min(1.0, dt / p_.tau_thrust_s);
  // Wind: mean + first-order Gauss-Markov gusts.
  if (p_.gust_sigma_m_s > 0) {
    const double a = std::exp(-dt / p_.gust_tau_s);
    const double b = p_.gust_sigma_m_s * std::sqrt(1 - a * a);
    gust_ = a * gust_ + b * Eigen::Vector3d(rng_.normal(), rng_.normal(), 0.3 * rng_.normal());
  } else {
    gust_.setZero();
  }
  s_.wind = p_.wind_mean + gust_;
  const Eigen::Vector3d vrel = s_.v - s_.wind;
  const Eigen::Vector3d drag = -p_.drag_lin * vrel - p_.drag_quad * vrel.norm() * vrel;
  const Eigen::Vector3d thrust = -s_.thrust_n * R.col(2);
  const Eigen::Vector3d force_non_grav = thrust + drag;
  s_.a = force_non_grav / p_.mass_kg + Eigen::Vector3d(0, 0, kGravity);
  s_.specific_force_b = R.transpose() * (force_non_grav / p_.mass_kg);
  s_.v += s_.a * dt;
  s_.p += s_.v * dt;
  if (s_.p.z() > 0) {  // on the ground: no going below it
    s_.p.z() = 0;
    if (s_.v.z() > 0) s_.v.z() = 0;
  }
}

}  // namespace kestrel::hal::sim
