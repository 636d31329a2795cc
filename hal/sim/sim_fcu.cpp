#include "hal/sim/sim_fcu.h"

#include <algorithm>
#include <cmath>

#include "hal/mavlink/messages_gcs.h"

namespace kestrel::hal::sim {
namespace {
namespace mv = kestrel::hal::mavlink;
constexpr std::uint32_t kPx4MainPosctl = 3;
constexpr std::uint32_t kPx4MainOffboard = 6;
constexpr std::uint32_t kCopterGuided = 4, kCopterLoiter = 5;
constexpr std::uint8_t kMavFrameBodyNed = 8;
constexpr std::uint8_t kMavTypeQuadrotor = 2;
std::int64_t period_of(double hz) { return hz > 0 ? static_cast<std::int64_t>(1e9 / hz) : 0; }
Eigen::Vector3d clamp_norm(const Eigen::Vector3d& v, double lim) {
  const double n = v.norm();
  return n > lim ? Eigen::Vector3d(v * (lim / n)) : v;
}
}  // namespace

void SimFcu::init(const SimFcuConfig& cfg, FcuLink& link, const VehicleState& s0, std::uint64_t seed) {
  cfg_ = cfg;
  link_ = &link;
  parser_.reset();
  parser_.reset_stats();
  enc_ = mv::LinkEncoder(cfg.sysid, cfg.compid);
  rng_.reseed(seed, 501);
  mode_ = FcuMode::kHold;
  hold_mode_ = cfg.autopilot == SimAutopilot::kPx4 ? kPx4MainPosctl << 16 : kCopterLoiter;
  guided_holding_ = false;
  armed_ = true;
  faults_ = FcuFaultSwitches{};
  stats_ = SimFcuStats{};
  sp_mask_ = 0;
  last_sp_ns_ = -1;
  hold_p_ = s0.p;
  hold_yaw_ = yaw_of(s0.q_nb);
  yaw_sp_ = hold_yaw_;
  yaw_ff_ = 0;
  yaw_t_ns_ = -1;
  const double g = cfg.gcs_streams ? 1.0 : 0.0;
  const double rates[kStreams] = {cfg.heartbeat_hz, cfg.attitude_hz, cfg.imu_hz, cfg.local_position_hz,
                                  cfg.distance_hz, 4 * g, 4 * g, 1 * g};
  for (std::size_t i = 0; i < kStreams; ++i) {
    period_ns_[i] = period_of(rates[i]);
    next_ns_[i] = static_cast<std::int64_t>(i) * 1'000'000;  // stagger the streams by 1 ms
  }
  gyro_bias_ = Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal()) * cfg.imu.gyro_bias_rad_s;
  accel_bias_ = Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal()) * cfg.imu.accel_bias_m_s2;
  have_att_ = have_imu_ = false;
  gcs_ = mv::LinkEncoder(255, 190);
  follow_sent_ = false;
  restart_sent_ = false;
}

template <typename M>
void SimFcu::send(const M& m) {
  const std::size_t n = enc_.encode(m, tx_.data(), tx_.size());
  if (n == 0) return;
  std::size_t w = 0;
  (void)link_->write(tx_.data(), n, w);
  if (w < n) stats_.tx_bytes_refused += static_cast<std::uint32_t>(n - w);
}

void SimFcu::enter_hold(const VehicleState& truth) {
  mode_ = FcuMode::kHold;
  hold_p_ = truth.p;
  hold_yaw_ = yaw_of(truth.q_nb);
  ++stats_.mode_changes;
}

void SimFcu::handle_setpoint(const mv::SetPositionTargetLocalNed& m, std::int64_t now_ns, const VehicleState& truth) {
  if (m.target_system != 0 && m.target_system != cfg_.sysid) return;
  const float vals[11] = {m.x, m.y, m.z, m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw, m.yaw_rate};
  const std::uint16_t mask = m.type_mask;
  for (int i = 0; i < 11; ++i) {
    const int bit = i < 9 ? i : i + 1;  // bit 9 is "force", yaw is bit 10, yaw rate bit 11
    if (!(mask & (1u << bit)) && !std::isfinite(vals[i])) {
      ++stats_.setpoints_rejected;
      return;
    }
  }
  if (m.coordinate_frame != mv::kMavFrameLocalNed && m.coordinate_frame != kMavFrameBodyNed) {
    ++stats_.setpoints_rejected;
    return;
  }
  if (mask == mv::kTypeMaskAccelOnly || mask == mv::kTypeMaskAccelYawRate) ++stats_.setpoints_accel;
  else if (mask == mv::kTypeMaskVelocityYawRate) ++stats_.setpoints_vel;
  else ++stats_.setpoints_other;
  Eigen::Vector3d pos(m.x, m.y, m.z), vel(m.vx, m.vy, m.vz), acc(m.afx, m.afy, m.afz);
  if (m.coordinate_frame == kMavFrameBodyNed) {  // rotate by heading only
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(yaw_of(truth.q_nb), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pos = truth.p + Ry * pos;
    vel = Ry * vel;
    acc = Ry * acc;
  }
  sp_mask_ = mask;
  sp_pos_ = pos;
  sp_vel_ = vel;
  sp_acc_ = acc;
  sp_yaw_ = m.yaw;
  sp_yaw_rate_ = m.yaw_rate;
  last_sp_ns_ = now_ns;
  guided_holding_ = false;
  if (mode_ != FcuMode::kOffboard && cfg_.auto_offboard) {
    mode_ = FcuMode::kOffboard;
    yaw_sp_ = yaw_of(truth.q_nb);
    ++stats_.mode_changes;
  }
}

void SimFcu::handle(const mv::Frame& f, std::int64_t now_ns, const VehicleState& truth) {
  if (f.msgid == mv::SetPositionTargetLocalNed::kId) {
    handle_setpoint(f.as<mv::SetPositionTargetLocalNed>(), now_ns, truth);
    return;
  }
  if (f.msgid == mv::CommandAck::kId && f.compid == mv::kMavCompIdOnboardComputer) {
    ++stats_.acks_from_companion;
    return;
  }
  if (f.msgid != mv::CommandLong::kId) return;
  const auto c = f.as<mv::CommandLong>();
  if (c.target_system != 0 && c.target_system != cfg_.sysid) return;
  if (c.target_component != 0 && c.target_component != cfg_.compid) return;
  ++stats_.commands;
  mv::CommandAck ack;
  ack.command = c.command;
  ack.target_system = f.sysid;
  ack.target_component = f.compid;
  ack.result = mv::kMavResultAccepted;
  if (c.command == mv::kMavCmdSetMessageInterval) {
    const auto id = static_cast<std::uint32_t>(c.param1);
    int slot = -1;
    if (id == mv::Heartbeat::kId) slot = 0;
    if (id == mv::AttitudeQuaternion::kId) slot = 1;
    if (id == mv::HighresImu::kId) slot = 2;
    if (id == mv::LocalPositionNed::kId) slot = 3;
    if (id == mv::DistanceSensor::kId) slot = 4;
    if (slot < 0 || !std::isfinite(c.param2)) {
      ack.result = mv::kMavResultDenied;
    } else if (c.param2 < 0) {
      period_ns_[static_cast<std::size_t>(slot)] = 0;
    } else if (c.param2 > 0) {
      period_ns_[static_cast<std::size_t>(slot)] = static_cast<std::int64_t>(c.param2) * 1000;
      next_ns_[static_cast<std::size_t>(slot)] = now_ns;
    }
  } else if (c.command == mv::kMavCmdDoSetMode && cfg_.autopilot == SimAutopilot::kArduCopter) {
    const auto mode = static_cast<std::uint32_t>(c.param2);
    if (mode == kCopterGuided) {
      if (mode_ != FcuMode::kOffboard) ++stats_.mode_changes;
      mode_ = FcuMode::kOffboard;
      yaw_sp_ = yaw_of(truth.q_nb);
      // GUIDED starts by holding where it is until a setpoint arrives.
      sp_mask_ = 0xDF8;
      sp_pos_ = truth.p;
      guided_holding_ = true;
    } else {
      enter_hold(truth);
      hold_mode_ = mode;
    }
  } else if (c.command == mv::kMavCmdDoSetMode) {
    const auto main_mode = static_cast<std::uint32_t>(c.param2);
    if (main_mode == kPx4MainOffboard) {
      // PX4 refuses OFFBOARD unless setpoints are already streaming.
      if (last_sp_ns_ >= 0 && now_ns - last_sp_ns_ < static_cast<std::int64_t>(cfg_.setpoint_timeout_s * 1e9)) {
        if (mode_ != FcuMode::kOffboard) ++stats_.mode_changes;
        mode_ = FcuMode::kOffboard;
      } else {
        ack.result = mv::kMavResultTemporarilyRejected;
      }
    } else {
      enter_hold(truth);
      hold_mode_ = (main_mode << 16) | (static_cast<std::uint32_t>(c.param3) << 24);
    }
  } else if (c.command == mv::kMavCmdComponentArmDisarm) {
    armed_ = c.param1 > 0.5f;
  } else {
    ack.result = mv::kMavResultUnsupported;
  }
  send(ack);
}

void SimFcu::relay_gcs_command(const mv::CommandLong& c) {
  const std::size_t n = gcs_.encode(c, tx_.data(), tx_.size());
  std::size_t w = 0;
  if (n > 0) (void)link_->write(tx_.data(), n, w);
  ++stats_.gcs_commands;
}

double SimFcu::range_reading(const VehicleState& truth, const World& world, bool& in_range) {
  const Eigen::Vector3d down = truth.q_nb * Eigen::Vector3d(0, 0, 1);
  const double t = world.raycast(truth.p, down, cfg_.range.max_m + 5, true);
  const double outlier_p = faults_.range_outlier_prob >= 0 ? faults_.range_outlier_prob : cfg_.range.outlier_prob;
  const double dropout_p = faults_.range_dropout_prob >= 0 ? faults_.range_dropout_prob : cfg_.range.dropout_prob;
  double d = t < 0 ? cfg_.range.max_m + 1 : t + rng_.normal(cfg_.range.sigma_m);
  if (rng_.chance(dropout_p)) {
    ++stats_.range_dropouts;
    d = cfg_.range.max_m + 1;
  } else if (rng_.chance(outlier_p)) {
    ++stats_.range_outliers;
    d = rng_.uniform(cfg_.range.min_m, cfg_.range.max_m);
  }
  in_range = d >= cfg_.range.min_m && d <= cfg_.range.max_m;
  return d;
}

void SimFcu::step(std::int64_t now_ns, const VehicleState& truth, const World& world) {
  // Receive.
  std::uint8_t buf[512];
  for (int guard = 0; guard < 64; ++guard) {
    std::size_t n = 0;
    if (link_->read(buf, sizeof buf, n) != LinkStatus::kOk || n == 0) break;
    parser_.parse(buf, n, [&](const mv::Frame& f) { handle(f, now_ns, truth); });
  }
  // Ground station command relayed to Kestrel (start following; optionally once more later).
  const bool first = !follow_sent_ && cfg_.start_follow_s >= 0 && now_ns >= static_cast<std::int64_t>(cfg_.start_follow_s * 1e9);
  const bool again = !restart_sent_ && cfg_.restart_follow_s >= 0 && now_ns >= static_cast<std::int64_t>(cfg_.restart_follow_s * 1e9);
  if (first || again) {
    if (first) follow_sent_ = true;
    if (again) restart_sent_ = true;
    mv::CommandLong c;
    c.command = mv::kMavCmdUser1;
    c.target_system = cfg_.sysid;
    c.target_component = mv::kMavCompIdOnboardComputer;
    relay_gcs_command(c);
  }
  // Yaw setpoint: integrate a yaw-rate setpoint, take an absolute yaw, or hold.
  {
    const double dt = yaw_t_ns_ >= 0 ? static_cast<double>(now_ns - yaw_t_ns_) * 1e-9 : 0.0;
    yaw_t_ns_ = now_ns;
    yaw_ff_ = 0;
    if (mode_ == FcuMode::kOffboard && armed_) {
      const bool use_yaw = !(sp_mask_ & 1024), use_rate = !(sp_mask_ & 2048);
      if (use_yaw) {
        yaw_sp_ = sp_yaw_;
      } else if (use_rate && std::isfinite(sp_yaw_rate_)) {
        yaw_ff_ = sp_yaw_rate_;
        yaw_sp_ = wrap_pi(yaw_sp_ + sp_yaw_rate_ * dt);
      }
    } else {
      yaw_sp_ = hold_yaw_;
    }
  }
  // Offboard loss: hover where we are (PX4 leaves OFFBOARD; ArduCopter stays in GUIDED).
  if (mode_ == FcuMode::kOffboard && !guided_holding_ &&
      (last_sp_ns_ < 0 || now_ns - last_sp_ns_ > static_cast<std::int64_t>(cfg_.setpoint_timeout_s * 1e9))) {
    if (cfg_.autopilot == SimAutopilot::kArduCopter) {
      sp_mask_ = 0xDF8;  // position only: here
      sp_pos_ = truth.p;
      guided_holding_ = true;
    } else {
      enter_hold(truth);
    }
    ++stats_.hold_fallbacks;
  }
  // Transmit due telemetry.
  const auto time_boot_ms = static_cast<std::uint32_t>(now_ns / 1'000'000);
  for (std::size_t s = 0; s < kStreams; ++s) {
    if (period_ns_[s] <= 0 || now_ns < next_ns_[s]) continue;
    next_ns_[s] += period_ns_[s];
    if (next_ns_[s] <= now_ns) next_ns_[s] = now_ns + period_ns_[s];
    if (faults_.telemetry_off) continue;
    if (s >= 5) {
      send_gcs_stream(s, time_boot_ms, truth);
    } else if (s == 0) {
      if (faults_.heartbeat_off) continue;
      mv::Heartbeat hb;
      hb.type = kMavTypeQuadrotor;
      hb.autopilot = cfg_.autopilot == SimAutopilot::kPx4 ? mv::kMavAutopilotPx4 : mv::kMavAutopilotArdupilot;
      hb.base_mode = static_cast<std::uint8_t>(mv::kMavModeFlagCustomModeEnabled | (armed_ ? mv::kMavModeFlagSafetyArmed : 0));
      hb.custom_mode = custom_mode();
      hb.system_status = mv::kMavStateActive;
      send(hb);
      ++stats_.heartbeats;
    } else if (s == 1) {
      if (!faults_.attitude_stale || !have_att_) {
        const double sa = cfg_.imu.attitude_sigma_rad;
        const Eigen::Vector3d err(rng_.normal(sa) + cfg_.imu.attitude_bias_rad, rng_.normal(sa) + cfg_.imu.attitude_bias_rad,
                                  rng_.normal(sa));
        Eigen::Quaterniond q = truth.q_nb;
        if (err.norm() > 0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(err.norm(), err.normalized()));
        q.normalize();
        const Eigen::Vector3d w = truth.omega_b + gyro_bias_ +
                                  Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal()) * cfg_.imu.gyro_sigma_rad_s;
        last_att_.time_boot_ms = time_boot_ms;
        last_att_.q1 = static_cast<float>(q.w());
        last_att_.q2 = static_cast<float>(q.x());
        last_att_.q3 = static_cast<float>(q.y());
        last_att_.q4 = static_cast<float>(q.z());
        last_att_.rollspeed = static_cast<float>(w.x());
        last_att_.pitchspeed = static_cast<float>(w.y());
        last_att_.yawspeed = static_cast<float>(w.z());
        have_att_ = true;
      }
      send(last_att_);
      ++stats_.attitude;
    } else if (s == 2) {
      if (!faults_.imu_stale || !have_imu_) {
        const Eigen::Vector3d a = truth.specific_force_b + accel_bias_ +
                                  Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal()) * cfg_.imu.accel_sigma_m_s2;
        const Eigen::Vector3d w = truth.omega_b + gyro_bias_ +
                                  Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal()) * cfg_.imu.gyro_sigma_rad_s;
        last_imu_.time_usec = static_cast<std::uint64_t>(now_ns / 1000);
        last_imu_.xacc = static_cast<float>(a.x());
        last_imu_.yacc = static_cast<float>(a.y());
        last_imu_.zacc = static_cast<float>(a.z());
        last_imu_.xgyro = static_cast<float>(w.x());
        last_imu_.ygyro = static_cast<float>(w.y());
        last_imu_.zgyro = static_cast<float>(w.z());
        last_imu_.fields_updated = 0x3F;
        have_imu_ = true;
      }
      send(last_imu_);
      ++stats_.imu;
    } else if (s == 3) {
      mv::LocalPositionNed lp;
      lp.time_boot_ms = time_boot_ms;
      lp.x = static_cast<float>(truth.p.x() + rng_.normal(0.02));
      lp.y = static_cast<float>(truth.p.y() + rng_.normal(0.02));
      lp.z = static_cast<float>(truth.p.z() + rng_.normal(0.02));
      lp.vx = static_cast<float>(truth.v.x() + rng_.normal(0.02));
      lp.vy = static_cast<float>(truth.v.y() + rng_.normal(0.02));
      lp.vz = static_cast<float>(truth.v.z() + rng_.normal(0.02));
      send(lp);
      ++stats_.local_position;
    } else {
      bool in_range = false;
      const double d = range_reading(truth, world, in_range);
      mv::DistanceSensor ds;
      ds.time_boot_ms = time_boot_ms;
      ds.min_distance = static_cast<std::uint16_t>(std::lround(cfg_.range.min_m * 100));
      ds.max_distance = static_cast<std::uint16_t>(std::lround(cfg_.range.max_m * 100));
      ds.current_distance = static_cast<std::uint16_t>(std::clamp(std::lround(d * 100), 0L, 65535L));
      ds.type = 0;  // laser
      ds.orientation = mv::kMavSensorRotationPitch270;
      ds.signal_quality = in_range ? 100 : 1;
      send(ds);
      ++stats_.distance;
    }
  }
}

std::uint32_t SimFcu::custom_mode() const {
  if (mode_ != FcuMode::kOffboard) return hold_mode_;
  return cfg_.autopilot == SimAutopilot::kPx4 ? kPx4MainOffboard << 16 : kCopterGuided;
}

void SimFcu::send_gcs_stream(std::size_t s, std::uint32_t time_boot_ms, const VehicleState& truth) {
  if (s == 5) {
    mv::AttitudeMsg a;
    a.time_boot_ms = time_boot_ms;
    const Eigen::Matrix3d R = truth.q_nb.toRotationMatrix();
    a.roll = static_cast<float>(std::atan2(R(2, 1), R(2, 2)));
    a.pitch = static_cast<float>(-std::asin(std::clamp(R(2, 0), -1.0, 1.0)));
    a.yaw = static_cast<float>(yaw_of(truth.q_nb));
    a.rollspeed = static_cast<float>(truth.omega_b.x());
    a.pitchspeed = static_cast<float>(truth.omega_b.y());
    a.yawspeed = static_cast<float>(truth.omega_b.z());
    send(a);
  } else if (s == 6) {
    constexpr double kEarthR = 6378137.0, kDeg = 180.0 / 3.14159265358979323846;
    mv::GlobalPositionInt g;
    g.time_boot_ms = time_boot_ms;
    const double lat = cfg_.home_lat_deg + truth.p.x() / kEarthR * kDeg;
    const double lon = cfg_.home_lon_deg + truth.p.y() / (kEarthR * std::cos(cfg_.home_lat_deg / kDeg)) * kDeg;
    g.lat = static_cast<std::int32_t>(std::lround(lat * 1e7));
    g.lon = static_cast<std::int32_t>(std::lround(lon * 1e7));
    g.relative_alt = static_cast<std::int32_t>(std::lround(-truth.p.z() * 1000));
    g.alt = static_cast<std::int32_t>(std::lround(cfg_.home_alt_m * 1000)) + g.relative_alt;
    g.vx = static_cast<std::int16_t>(std::clamp(std::lround(truth.v.x() * 100), -32767L, 32767L));
    g.vy = static_cast<std::int16_t>(std::clamp(std::lround(truth.v.y() * 100), -32767L, 32767L));
    g.vz = static_cast<std::int16_t>(std::clamp(std::lround(truth.v.z() * 100), -32767L, 32767L));
    double hdg = yaw_of(truth.q_nb) * kDeg;
    if (hdg < 0) hdg += 360;
    g.hdg = static_cast<std::uint16_t>(std::lround(hdg * 100) % 36000);
    send(g);
  } else {
    mv::SysStatus st;
    // gyro, accel, mag, abs pressure, GPS, position control, motor outputs, AHRS
    st.onboard_control_sensors_present = st.onboard_control_sensors_enabled =
        st.onboard_control_sensors_health = 0x1 | 0x2 | 0x4 | 0x8 | 0x20 | 0x4000 | 0x8000 | 0x200000;
    st.load = 300;
    st.voltage_battery = 16200;
    st.current_battery = 1500;
    st.battery_remaining = 80;
    send(st);
  }
}

AccelCommand SimFcu::command(const VehicleState& truth) const {
  AccelCommand c;
  const double yaw = yaw_of(truth.q_nb);
  if (mode_ == FcuMode::kHold || !armed_) {
    const Eigen::Vector3d v_sp = clamp_norm(cfg_.pos_gain * (hold_p_ - truth.p), 5.0);
    c.accel_ned = clamp_norm(cfg_.vel_gain * (v_sp - truth.v), cfg_.accel_limit_m_s2);
    c.use_yaw_rate = false;
    c.yaw_rad = hold_yaw_;
    return c;
  }
  const bool use_pos = (sp_mask_ & 0x7) != 0x7;
  const bool use_vel = (sp_mask_ & 0x38) != 0x38;
  const bool use_acc = (sp_mask_ & 0x1C0) != 0x1C0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  if (use_pos) {
    const Eigen::Vector3d v_sp = clamp_norm(cfg_.pos_gain * (sp_pos_ - truth.p) + (use_vel ? sp_vel_ : Eigen::Vector3d::Zero()), 12.0);
    a = cfg_.vel_gain * (v_sp - truth.v);
  } else if (use_vel) {
    a = cfg_.vel_gain * (sp_vel_ - truth.v);
  }
  if (use_acc) a += sp_acc_;
  c.accel_ned = clamp_norm(a, cfg_.accel_limit_m_s2);
  c.use_yaw_rate = false;
  c.yaw_rad = yaw_sp_;
  c.yaw_rate_rad_s = yaw_ff_;
  (void)yaw;
  return c;
}

}  // namespace kestrel::hal::sim
