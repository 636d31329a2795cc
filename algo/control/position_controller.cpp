#include "algo/control/position_controller.h"

#include <cmath>

namespace kestrel::algo {
namespace {

Eigen::Vector2f clamp_norm(const Eigen::Vector2f& v, float max, bool& clamped) {
  const float n = v.norm();
  if (n > max && n > 0.0f) {
    clamped = true;
    return v * (max / n);
  }
  return v;
}

}  // namespace

Eigen::Vector2f position_law(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v,
                             const Eigen::Vector2f& eps_d_v, float lambda, float k1, float k2) {
  return ((k1 + k2) * eps_dot_v + (k1 * k2) * (eps_v - eps_d_v)) / lambda;
}

Eigen::Vector2f position_law_limited(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v,
                                     const Eigen::Vector2f& eps_d_v, float lambda, float k1, float k2,
                                     float closing_speed_max_mps) {
  const float kv = k1 + k2, kp = k1 * k2 / (k1 + k2);
  Eigen::Vector2f r_d = -kp * (eps_v - eps_d_v);  // LOS-rate demand, 1/s
  const float r_max = closing_speed_max_mps * lambda;
  const float n = r_d.norm();
  if (n > r_max && n > 0.0f) r_d *= r_max / n;
  return (kv / lambda) * (eps_dot_v - r_d);
}

void PositionController::reset(const Eigen::Vector3f& v0_ned) {
  v_int_ = v0_ned.allFinite() ? v0_ned : Eigen::Vector3f::Zero();
  v_int_.z() = 0.0f;
  bool c = false;
  v_int_.head<2>() = clamp_norm(v_int_.head<2>(), p_.vel_max_mps, c);
}

void PositionController::step(const Eigen::Vector2f& eps_v, const Eigen::Vector2f& eps_dot_v,
                              float lambda, const Eigen::Matrix3f& r_nv,
                              const Eigen::Vector3f* vel_meas_ned, float dt_s, PositionOutput& out,
                              const Eigen::Vector2f& a_ff_v) {
  out.a_v = position_law_limited(eps_v, eps_dot_v, p_.eps_d_v, lambda, p_.k1, p_.k2, p_.closing_speed_max_mps);
  if (a_ff_v.allFinite()) out.a_v += a_ff_v;
  const Eigen::Vector3f a_n = r_nv * Eigen::Vector3f(out.a_v.x(), out.a_v.y(), 0.0f);
  const Eigen::Vector2f v = (vel_meas_ned != nullptr) ? Eigen::Vector2f(vel_meas_ned->head<2>())
                                                      : Eigen::Vector2f(v_int_.head<2>());
  const Eigen::Vector2f a_cmd = a_n.head<2>();
  bool sat = false;
  Eigen::Vector2f a = clamp_norm(a_cmd, p_.accel_max_mps2, sat);
  // Velocity limit.
  const float s = v.norm();
  out.vel_limited = false;
  if (s > 1e-3f && s >= 0.98f * p_.vel_max_mps) {
    const Eigen::Vector2f n = v / s;
    const float outward = a.dot(n);
    if (outward > 0.0f) a -= outward * n;
    if (s > p_.vel_max_mps) a -= p_.vel_limit_gain * (s - p_.vel_max_mps) * n;
    a = clamp_norm(a, p_.accel_max_mps2, sat);
    out.vel_limited = true;
  }
  out.accel_saturated = sat;
  out.accel_ned = Eigen::Vector3f(a.x(), a.y(), 0.0f);
  // Integrated velocity setpoint.
  bool c = false;
  v_int_.head<2>() = clamp_norm(v_int_.head<2>() + a * dt_s, p_.vel_max_mps, c);
  v_int_.z() = 0.0f;
  out.vel_limited = out.vel_limited || c;
  // Velocity setpoint for autopilots without acceleration input.
  const Eigen::Vector2f vb = (vel_meas_ned != nullptr) ? v : Eigen::Vector2f(v_int_.head<2>());
  bool cv = false;
  const Eigen::Vector2f vsp = clamp_norm(vb + p_.autopilot_vel_tau_s * a, p_.vel_max_mps, cv);
  out.vel_limited = out.vel_limited || cv;
  out.vel_ned = Eigen::Vector3f(vsp.x(), vsp.y(), 0.0f);
}

}  // namespace kestrel::algo
