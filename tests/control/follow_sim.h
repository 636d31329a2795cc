// Test harness: point-mass multirotor (first-order acceleration lag, thrust-aligned tilt, yaw
// integrator) over flat ground at z = 0 (NED), with a constant-velocity ground target. The
// camera measurement eps^c, eps_dot^c is computed from the TRUE geometry (no vision), the
// attitude and body rates from the simulated rotation. The truth eps^v is computed
// independently of algo/control for the 45-deg default mount.
#pragma once
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "algo/control/follow_controller.h"

namespace kestrel::test {

struct FollowSim {
  // Vehicle.
  Eigen::Vector3f p = Eigen::Vector3f(0, 0, -10), v = Eigen::Vector3f::Zero();
  Eigen::Vector3f a = Eigen::Vector3f::Zero();  // actual acceleration (lagged)
  float drag_per_s = 0.0f;  // linear aerodynamic drag the autopilot does not compensate
  float yaw = 0, yaw_rate = 0;
  Eigen::Matrix3f r_nb = Eigen::Matrix3f::Identity();
  Eigen::Vector3f omega_b = Eigen::Vector3f::Zero();
  // Target.
  Eigen::Vector3f pt = Eigen::Vector3f(10, 0, 0), vt = Eigen::Vector3f::Zero();
  // Camera mount (body -> camera).
  Eigen::Matrix3f r_cb = algo::camera_mount_pitched_down(0.78539816f);
  float tau_a = 0.1f;     // acceleration lag
  float k_brake = 2.0f;   // autopilot velocity gain (hold / velocity setpoints)
  float a_lim = 6.0f;     // autopilot's own acceleration limit
  std::int64_t t_ns = 0;
  std::uint32_t id = 7;

  // Make the attitude consistent with a and yaw (call after setting them).
  void settle() {
    r_nb = attitude_from(a, yaw);
    omega_b.setZero();
  }

  static Eigen::Matrix3f rot_z(float y) {
    return Eigen::AngleAxisf(y, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  }

  Eigen::Matrix3f attitude_from(const Eigen::Vector3f& acc, float psi) const {
    const Eigen::Vector3f f = acc - Eigen::Vector3f(0, 0, 9.81f);  // specific force
    const Eigen::Vector3f zb = -f.normalized();
    const Eigen::Vector3f xc(std::cos(psi), std::sin(psi), 0);
    const Eigen::Vector3f yb = zb.cross(xc).normalized();
    const Eigen::Vector3f xb = yb.cross(zb);
    Eigen::Matrix3f r;
    r.col(0) = xb;
    r.col(1) = yb;
    r.col(2) = zb;
    return r;
  }

  // Virtual frame of the 45-deg forward mount: x = vehicle right, y = vehicle back (level).
  void virtual_axes(Eigen::Vector3f& xv, Eigen::Vector3f& yv) const {
    xv = Eigen::Vector3f(-std::sin(yaw), std::cos(yaw), 0);
    yv = Eigen::Vector3f(-std::cos(yaw), -std::sin(yaw), 0);
  }
  // The horizontal part of a NED vector in the virtual frame.
  Eigen::Vector2f to_virtual(const Eigen::Vector3f& d) const {
    Eigen::Vector3f xv, yv;
    virtual_axes(xv, yv);
    return Eigen::Vector2f(xv.dot(d), yv.dot(d));
  }

  // Place the target so that the true virtual LOS is eps_v (vehicle level at this yaw).
  void place_target(const Eigen::Vector2f& eps_v) {
    const float h = -p.z();
    Eigen::Vector3f xv, yv;
    virtual_axes(xv, yv);
    pt = p + h * (eps_v.x() * xv + eps_v.y() * yv + Eigen::Vector3f(0, 0, 1));
    pt.z() = 0;
  }

  Eigen::Vector2f true_eps_v() const {
    const Eigen::Vector3f d = pt - p;
    return to_virtual(d) / d.z();
  }

  algo::Attitude attitude() const {
    algo::Attitude at;
    at.q_nb = Eigen::Quaternionf(r_nb);
    at.rates_body = omega_b;
    at.t_ns = t_ns;
    at.valid = true;
    return at;
  }
  // What a body-fixed downward rangefinder reads: the slant range along body z (the controller
  // multiplies it by cos(roll) cos(pitch) = R_nb(2,2), HeightParams::tilt_compensate).
  algo::HeightSample height() const { return {-p.z() / std::fmax(0.1f, r_nb(2, 2)), t_ns, true}; }
  algo::VelocitySample velocity() const { return {v, t_ns, true}; }

  // True normalized image position and rate of the target.
  bool track(algo::TrackReport& tr) const {
    const Eigen::Matrix3f r_cn = r_cb * r_nb.transpose();
    const Eigen::Vector3f pc = r_cn * (pt - p);
    if (pc.z() < 0.05f) return false;
    const Eigen::Vector3f w_c = r_cb * omega_b;
    const Eigen::Vector3f pc_dot = r_cn * (vt - v) - w_c.cross(pc);
    tr = algo::TrackReport{};
    tr.id = id;
    tr.good = true;
    tr.pos = pc.head<2>() / pc.z();
    tr.vel = (pc_dot.head<2>() - tr.pos * pc_dot.z()) / pc.z();
    return true;
  }

  // Advance by dt with sub-steps, applying the setpoint the way an autopilot would.
  void advance(const algo::Setpoint& sp, float dt, int sub = 10) {
    const float h = dt / static_cast<float>(sub);
    for (int i = 0; i < sub; ++i) {
      Eigen::Vector3f a_cmd;
      if (sp.mode == algo::SetpointMode::kAccel) {
        a_cmd = sp.accel_ned;
      } else if (sp.mode == algo::SetpointMode::kVelocity) {
        a_cmd = k_brake * (sp.vel_ned - v);
      } else {
        a_cmd = -k_brake * v;
      }
      if (a_cmd.norm() > a_lim) a_cmd *= a_lim / a_cmd.norm();
      a += (h / (tau_a + h)) * (a_cmd - a);
      v += (a - drag_per_s * v) * h;
      p += v * h;
      if (sp.yaw_rate_valid)
        yaw_rate = sp.yaw_rate_rps;
      else if (sp.yaw_valid)
        yaw_rate = 3.0f * algo::wrap_pi(sp.yaw_rad - yaw);
      yaw = algo::wrap_pi(yaw + yaw_rate * h);
      const Eigen::Matrix3f r_new = attitude_from(a, yaw);
      const Eigen::AngleAxisf d(r_nb.transpose() * r_new);
      omega_b = d.axis() * (d.angle() / h);
      if (!omega_b.allFinite()) omega_b.setZero();
      r_nb = r_new;
      pt += vt * h;
    }
    t_ns += static_cast<std::int64_t>(std::llround(dt * 1e9));
  }
};

}  // namespace kestrel::test
