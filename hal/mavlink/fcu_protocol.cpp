#include "hal/mavlink/fcu_protocol.h"

#include <cmath>
#include <cstdio>

namespace kestrel::hal::mavlink {
namespace {

constexpr std::uint32_t kStreamIds[FcuProtocol::kStreamCount] = {
    AttitudeQuaternion::kId, HighresImu::kId, LocalPositionNed::kId, DistanceSensor::kId};
constexpr std::uint32_t kPx4MainModeOffboard = 6;
constexpr std::uint32_t kArduCopterModeGuided = 4;

bool finite3(const float (&v)[3]) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// A track id in a command's float parameter: a whole number in lo .. 4e9 (2.5 is refused, not
// truncated to track 2).
bool whole_track_id(float p, float lo) {
  return std::isfinite(p) && p >= lo && p <= 4.0e9f && p == std::floor(p);
}

}  // namespace

const char* to_string(FcuStatus s) {
  switch (s) {
    case FcuStatus::kOk: return "ok";
    case FcuStatus::kDryRun: return "dry run";
    case FcuStatus::kNotConnected: return "fcu not connected";
    case FcuStatus::kNotPermitted: return "not permitted by config";
    case FcuStatus::kInvalid: return "invalid input";
    case FcuStatus::kTxFull: return "tx queue full";
  }
  return "?";
}

FcuProtocol::FcuProtocol(FcuLink& link, const rt::Clock& clock, const FcuConfig& cfg, TlogWriter* tlog)
    : link_(link),
      clock_(clock),
      cfg_(cfg),
      tlog_(tlog),
      enc_(cfg.system_id, cfg.component_id),
      gate_(cfg.gate),
      signing_(cfg.signing) {
  next_hb_ns_ = clock_.now_ns();
}

std::uint64_t FcuProtocol::tlog_time_us() const {
  return static_cast<std::uint64_t>(clock_.now_ns() / rt::kNsPerUs + cfg_.tlog_offset_us);
}

template <typename M>
FcuStatus FcuProtocol::send(const M& m) {
  if (enc_.sysid() == 0) return FcuStatus::kNotConnected;
  std::uint8_t buf[kMaxFrameLen];
  std::size_t n = enc_.encode(m, buf, sizeof buf);
  if (n == 0) return FcuStatus::kInvalid;
  if (signing_.enabled()) {
    signing_.observe_time(signing_timestamp_from_unix_us(clock_.now_ns() / rt::kNsPerUs + cfg_.unix_offset_us));
    n = signing_.sign(buf, n, sizeof buf);
    if (n == 0) return FcuStatus::kInvalid;
  }
  return queue(M::kId, buf, n);
}

FcuStatus FcuProtocol::send_raw(const std::uint8_t* frame, std::size_t n) {
  if (frame == nullptr || n == 0 || n > kMaxFrameLen) return FcuStatus::kInvalid;
  return queue(0xFFFFFFFFu, frame, n);  // not ours: not shown to the observer again
}

FcuStatus FcuProtocol::queue(std::uint32_t msgid, const std::uint8_t* buf, std::size_t n) {
  if (tx_n_ + n > tx_.size()) {
    flush_tx();
    if (tx_n_ + n > tx_.size()) {
      ++stats_.tx_dropped;
      return FcuStatus::kTxFull;
    }
  }
  for (std::size_t i = 0; i < n; ++i) tx_[tx_n_ + i] = buf[i];
  tx_n_ += n;
  ++stats_.tx_frames;
  if (tlog_ != nullptr) (void)tlog_->append(tlog_time_us(), buf, n);
  if (observer_ != nullptr && msgid != 0xFFFFFFFFu) observer_->on_tx_frame(msgid, buf, n);
  flush_tx();
  return FcuStatus::kOk;
}

void FcuProtocol::flush_tx() {
  if (tx_n_ == 0) return;
  std::size_t w = 0;
  const LinkStatus s = link_.write(tx_.data(), tx_n_, w);
  if (s != LinkStatus::kOk && s != LinkStatus::kWouldBlock) return;
  if (w > tx_n_) w = tx_n_;
  for (std::size_t i = w; i < tx_n_; ++i) tx_[i - w] = tx_[i];
  tx_n_ -= w;
}

FcuStatus FcuProtocol::send_command(std::uint16_t command, const float (&p)[7]) {
  if (enc_.sysid() == 0 || link_state_ != LinkState::kAlive) return FcuStatus::kNotConnected;
  CommandLong c;
  c.param1 = p[0];
  c.param2 = p[1];
  c.param3 = p[2];
  c.param4 = p[3];
  c.param5 = p[4];
  c.param6 = p[5];
  c.param7 = p[6];
  c.command = command;
  c.target_system = hb_.sysid;
  c.target_component = cfg_.fcu_component_id;
  return send(c);
}

void FcuProtocol::poll_rx() {
  std::uint8_t chunk[256];
  std::size_t total = 0;
  while (total < kMaxRxPerPoll) {
    std::size_t n = 0;
    const LinkStatus s = link_.read(chunk, sizeof chunk, n);
    if (s != LinkStatus::kOk || n == 0) break;
    total += n;
    parser_.parse(chunk, n, [this](const Frame& f) {
      if (tlog_ != nullptr) (void)tlog_->append(tlog_time_us(), f.raw.data(), f.raw_len);
      handle(f);
      if (observer_ != nullptr) observer_->on_rx_frame(f);
    });
  }
}

bool FcuProtocol::from_fcu(const Frame& f) const {
  return hb_.seen && f.sysid == hb_.sysid && f.compid == cfg_.fcu_component_id;
}

std::int64_t FcuProtocol::stamp_ms(std::uint32_t time_boot_ms, std::int64_t now) {
  if (!cfg_.time_sync) return now;
  // time_boot_ms truncates: the sample lies in [ms, ms + 1).
  return sync_ms_.to_local(static_cast<std::int64_t>(time_boot_ms) * rt::kNsPerMs + rt::kNsPerMs / 2, now);
}

void FcuProtocol::handle(const Frame& f) {
  const SignatureCheck sig = signing_.verify(f);
  if (!accepted(sig)) {
    ++stats_.frames_refused_signing;
    last_sig_refusal_ = sig;
    return;
  }
  const std::int64_t now = clock_.now_ns();
  switch (f.msgid) {
    case Heartbeat::kId: handle_heartbeat(f); return;
    case CommandLong::kId: handle_command(f); return;
    case CommandAck::kId: handle_ack(f); return;
    default: break;
  }
  if (!from_fcu(f)) return;
  if (f.msgid == AttitudeQuaternion::kId) {
    const auto m = f.as<AttitudeQuaternion>();
    const float qn = m.q1 * m.q1 + m.q2 * m.q2 + m.q3 * m.q3 + m.q4 * m.q4;
    if (!std::isfinite(qn) || qn < 0.5f || qn > 1.5f) return;  // not a rotation
    const float inv = 1.0f / std::sqrt(qn);
    att_.q_nb[0] = m.q1 * inv;
    att_.q_nb[1] = m.q2 * inv;
    att_.q_nb[2] = m.q3 * inv;
    att_.q_nb[3] = m.q4 * inv;
    att_.rates_body_rad_s[0] = m.rollspeed;
    att_.rates_body_rad_s[1] = m.pitchspeed;
    att_.rates_body_rad_s[2] = m.yawspeed;
    att_.time_boot_ms = m.time_boot_ms;
    att_.rx_ns = now;
    att_.t_ns = stamp_ms(m.time_boot_ms, now);
    ++att_.seq;
    att_.valid = true;
  } else if (f.msgid == HighresImu::kId) {
    const auto m = f.as<HighresImu>();
    if (m.time_usec > kMaxFcuTimeUs) {  // would overflow in ns: refuse the sample
      ++stats_.bad_times;
      return;
    }
    imu_.accel_m_s2[0] = m.xacc;
    imu_.accel_m_s2[1] = m.yacc;
    imu_.accel_m_s2[2] = m.zacc;
    imu_.gyro_rad_s[0] = m.xgyro;
    imu_.gyro_rad_s[1] = m.ygyro;
    imu_.gyro_rad_s[2] = m.zgyro;
    imu_.time_usec = m.time_usec;
    imu_.rx_ns = now;
    imu_.t_ns = cfg_.time_sync ? sync_us_.to_local(static_cast<std::int64_t>(m.time_usec) * rt::kNsPerUs, now) : now;
    ++imu_.seq;
    imu_.valid = finite3(imu_.accel_m_s2) && finite3(imu_.gyro_rad_s);
  } else if (f.msgid == LocalPositionNed::kId) {
    const auto m = f.as<LocalPositionNed>();
    lpos_.pos_ned_m[0] = m.x;
    lpos_.pos_ned_m[1] = m.y;
    lpos_.pos_ned_m[2] = m.z;
    lpos_.vel_ned_m_s[0] = m.vx;
    lpos_.vel_ned_m_s[1] = m.vy;
    lpos_.vel_ned_m_s[2] = m.vz;
    lpos_.time_boot_ms = m.time_boot_ms;
    lpos_.rx_ns = now;
    lpos_.t_ns = stamp_ms(m.time_boot_ms, now);
    ++lpos_.seq;
    lpos_.valid = finite3(lpos_.pos_ned_m) && finite3(lpos_.vel_ned_m_s);
  } else if (f.msgid == DistanceSensor::kId) {
    const auto m = f.as<DistanceSensor>();
    dist_.distance_m = 0.01f * static_cast<float>(m.current_distance);
    dist_.min_m = 0.01f * static_cast<float>(m.min_distance);
    dist_.max_m = 0.01f * static_cast<float>(m.max_distance);
    dist_.orientation = m.orientation;
    dist_.quality = m.signal_quality == 0 ? 255 : (m.signal_quality > 100 ? 100 : m.signal_quality);
    dist_.in_range = m.current_distance >= m.min_distance && m.current_distance <= m.max_distance &&
                     m.signal_quality != 1;  // 1 = invalid signal
    dist_.time_boot_ms = m.time_boot_ms;
    dist_.rx_ns = now;
    dist_.t_ns = stamp_ms(m.time_boot_ms, now);
    ++dist_.seq;
    dist_.valid = true;
  }
}

void FcuProtocol::handle_heartbeat(const Frame& f) {
  const auto m = f.as<Heartbeat>();
  if (f.compid != cfg_.fcu_component_id) return;  // GCSs, cameras, other onboard computers
  // Only an autopilot counts, and once pinned only that one (sysid and autopilot type).
  const bool autopilot = (m.autopilot == kMavAutopilotPx4 || m.autopilot == kMavAutopilotArdupilot) &&
                         m.type != kMavTypeGcs && m.type != kMavTypeOnboardController;
  if (pinned_autopilot_ == 0) {
    if (!autopilot || (cfg_.system_id != 0 && f.sysid != cfg_.system_id)) {
      ++stats_.foreign_heartbeats;
      return;
    }
    pinned_autopilot_ = m.autopilot;
    if (enc_.sysid() == 0) enc_.set_sysid(f.sysid);  // adopt the vehicle's system id
  } else if (!autopilot || f.sysid != hb_.sysid || m.autopilot != pinned_autopilot_) {
    ++stats_.foreign_heartbeats;
    return;
  }
  const std::int64_t now = clock_.now_ns();
  hb_.seen = true;
  hb_.t_ns = now;
  hb_.sysid = f.sysid;
  hb_.compid = f.compid;
  hb_.type = m.type;
  hb_.autopilot = m.autopilot;
  hb_.base_mode = m.base_mode;
  hb_.system_status = m.system_status;
  hb_.custom_mode = m.custom_mode;
  hb_.kind = m.autopilot == kMavAutopilotPx4         ? AutopilotKind::kPx4
             : m.autopilot == kMavAutopilotArdupilot ? AutopilotKind::kArduPilot
                                                     : AutopilotKind::kUnknown;
  hb_.armed = (m.base_mode & kMavModeFlagSafetyArmed) != 0;
  if (hb_.kind == AutopilotKind::kPx4) {
    hb_.offboard = ((m.custom_mode >> 16) & 0xFF) == kPx4MainModeOffboard;
  } else if (hb_.kind == AutopilotKind::kArduPilot) {
    hb_.offboard = m.custom_mode == kArduCopterModeGuided;
  } else {
    hb_.offboard = false;
  }
  last_fcu_hb_ns_ = now;
  if (link_state_ != LinkState::kAlive) {
    link_state_ = LinkState::kAlive;
    stream_index_ = 0;  // (re)configure the streams
    stream_tries_ = 0;
    stream_waiting_ = false;
    stream_next_ns_ = now;
  }
}

void FcuProtocol::ack(const CommandLong& c, std::uint8_t from_sys, std::uint8_t from_comp,
                      std::uint8_t result) {
  CommandAck a;
  a.command = c.command;
  a.result = result;
  a.target_system = from_sys;
  a.target_component = from_comp;
  (void)send(a);
  dedup_.remember(c, from_sys, from_comp, clock_.now_ns(), result);
  if (result == kMavResultAccepted) {
    ++stats_.commands_accepted;
  } else {
    ++stats_.commands_rejected;
  }
}

bool FcuProtocol::gate_command(const Frame& f, std::uint16_t command, std::uint8_t target_system,
                               std::uint8_t target_component, std::uint8_t own_compid) {
  const CommandGateIds ids{enc_.sysid(), own_compid != 0 ? own_compid : cfg_.component_id, pinned_sysid()};
  const CommandVerdict v = gate_.check(f, target_system, target_component, ids);
  if (v == CommandVerdict::kAccept) return true;
  if (refused(v)) {
    ++stats_.commands_refused;
    ++stats_.refused_by[static_cast<std::size_t>(v)];
    last_refusal_ = CommandRefusal{v, command, f.sysid, f.compid, clock_.now_ns()};
  }
  return false;
}

void FcuProtocol::handle_command(const Frame& f) {
  const auto c = f.as<CommandLong>();
  if (!gate_command(f, c.command, c.target_system, c.target_component)) return;
  const bool to_me = c.target_component == cfg_.component_id;
  if (std::uint8_t prev = 0; dedup_.retransmission(c, f.sysid, f.compid, clock_.now_ns(), prev)) {
    ack(c, f.sysid, f.compid, prev);  // acknowledged again, not executed again
    return;
  }
  GroundCommand g;
  g.t_ns = clock_.now_ns();
  g.from_sysid = f.sysid;
  g.from_compid = f.compid;
  switch (c.command) {
    case kMavCmdUser1:
      if (!whole_track_id(c.param1, 0)) {
        ack(c, f.sysid, f.compid, kMavResultDenied);
        return;
      }
      g.type = GroundCommandType::kStartFollow;
      g.track_id = static_cast<std::uint32_t>(c.param1);
      break;
    case kMavCmdUser2:
    case kMavCmdCameraStopTracking:
      g.type = GroundCommandType::kStopFollow;
      break;
    case kMavCmdUser3:
      if (!whole_track_id(c.param1, 1)) {
        ack(c, f.sysid, f.compid, kMavResultDenied);
        return;
      }
      g.type = GroundCommandType::kSelectTrack;
      g.track_id = static_cast<std::uint32_t>(c.param1);
      break;
    case kMavCmdCameraTrackPoint:
      if (!(c.param1 >= 0 && c.param1 <= 1 && c.param2 >= 0 && c.param2 <= 1)) {
        ack(c, f.sysid, f.compid, kMavResultDenied);
        return;
      }
      g.type = GroundCommandType::kSelectAtPoint;
      g.x01 = c.param1;
      g.y01 = c.param2;
      break;
    default:
      if (to_me) ack(c, f.sysid, f.compid, kMavResultUnsupported);
      return;
  }
  if (commands_.push(g) != rt::Status::kOk) {
    ack(c, f.sysid, f.compid, kMavResultTemporarilyRejected);
    return;
  }
  ack(c, f.sysid, f.compid, kMavResultAccepted);
}

void FcuProtocol::handle_ack(const Frame& f) {
  if (!from_fcu(f)) return;
  const auto a = f.as<CommandAck>();
  if ((a.target_system != 0 && a.target_system != enc_.sysid()) ||
      (a.target_component != 0 && a.target_component != cfg_.component_id)) {
    return;  // another component's ack (target fields are zero-filled when truncated/absent)
  }
  if (a.command == kMavCmdSetMessageInterval && stream_waiting_) {
    stream_waiting_ = false;
    if (a.result == kMavResultAccepted) {
      ++stream_index_;
      stream_tries_ = 0;
      stream_next_ns_ = clock_.now_ns();
    }
  } else if (a.command == kMavCmdDoSetMode) {
    mode_ack_ = a.result;
  } else if (a.command == kMavCmdComponentArmDisarm) {
    arm_ack_ = a.result;
  }
}

void FcuProtocol::step_streams(std::int64_t now) {
  if (link_state_ != LinkState::kAlive || stream_index_ >= kStreamCount) return;
  if (now < stream_next_ns_) return;
  if (stream_tries_ >= cfg_.max_request_tries) {  // give up on this stream, go on
    ++stats_.streams_failed;
    ++stream_index_;
    stream_tries_ = 0;
    stream_waiting_ = false;
    if (stream_index_ >= kStreamCount) return;
  }
  const float rates[kStreamCount] = {cfg_.attitude_rate_hz, cfg_.imu_rate_hz,
                                     cfg_.local_position_rate_hz, cfg_.distance_rate_hz};
  const float hz = rates[stream_index_];
  // interval in us; -1 disables the stream
  const float interval_us = (std::isfinite(hz) && hz > 0) ? 1.0e6f / hz : -1.0f;
  const float p[7] = {static_cast<float>(kStreamIds[stream_index_]), interval_us, 0, 0, 0, 0, 0};
  if (send_command(kMavCmdSetMessageInterval, p) == FcuStatus::kOk) ++stats_.stream_requests_sent;
  ++stream_tries_;
  stream_waiting_ = true;
  stream_next_ns_ = now + cfg_.request_retry_ns;
}

void FcuProtocol::step_tx() {
  const std::int64_t now = clock_.now_ns();
  if (link_state_ == LinkState::kAlive && now - last_fcu_hb_ns_ > cfg_.fcu_timeout_ns) {
    link_state_ = LinkState::kLost;
    ++stats_.lost_events;
  }
  if (now >= next_hb_ns_ && enc_.sysid() != 0) {
    Heartbeat hb;
    hb.type = kMavTypeOnboardController;
    hb.autopilot = kMavAutopilotInvalid;
    hb.base_mode = 0;
    hb.custom_mode = 0;
    hb.system_status = kMavStateActive;
    (void)send(hb);
    next_hb_ns_ += cfg_.heartbeat_period_ns;
    if (next_hb_ns_ <= now) next_hb_ns_ = now + cfg_.heartbeat_period_ns;  // after a stall
  }
  step_streams(now);
  flush_tx();
}

FcuStatus FcuProtocol::send_setpoint(const SetpointInput& sp) {
  SetPositionTargetLocalNed m;
  if (sp.mode == SetpointMode::kAcceleration || sp.mode == SetpointMode::kAccelerationYawRate) {
    const bool rate = sp.mode == SetpointMode::kAccelerationYawRate;
    if (!finite3(sp.accel_ned_m_s2) || (rate && !std::isfinite(sp.yaw_rate_rad_s))) return FcuStatus::kInvalid;
    m.afx = sp.accel_ned_m_s2[0];
    m.afy = sp.accel_ned_m_s2[1];
    m.afz = sp.accel_ned_m_s2[2];
    if (rate) m.yaw_rate = sp.yaw_rate_rad_s;
    m.type_mask = rate ? kTypeMaskAccelYawRate : kTypeMaskAccelOnly;
  } else if (sp.mode == SetpointMode::kVelocityYawRate) {
    if (!finite3(sp.vel_ned_m_s) || !std::isfinite(sp.yaw_rate_rad_s)) return FcuStatus::kInvalid;
    m.vx = sp.vel_ned_m_s[0];
    m.vy = sp.vel_ned_m_s[1];
    m.vz = sp.vel_ned_m_s[2];
    m.yaw_rate = sp.yaw_rate_rad_s;
    m.type_mask = kTypeMaskVelocityYawRate;
  } else {
    return FcuStatus::kInvalid;
  }
  if (cfg_.dry_run) {
    ++stats_.setpoints_dry_run;
    return FcuStatus::kDryRun;
  }
  if (link_state_ != LinkState::kAlive) return FcuStatus::kNotConnected;
  m.time_boot_ms = static_cast<std::uint32_t>(clock_.now_ns() / rt::kNsPerMs);
  m.target_system = hb_.sysid;
  m.target_component = cfg_.fcu_component_id;
  m.coordinate_frame = kMavFrameLocalNed;
  const FcuStatus s = send(m);
  if (s == FcuStatus::kOk) ++stats_.setpoints_sent;
  return s;
}

CameraTrackingImageStatus tracking_status_message(const TargetImageStatus& t) {
  CameraTrackingImageStatus m;
  m.target_data = kCameraTrackingTargetDataInStatus;
  if (!t.active) {
    m.tracking_status = kCameraTrackingStatusIdle;
    m.tracking_mode = kCameraTrackingModeNone;
    const float nan = std::nanf("");
    m.point_x = m.point_y = m.radius = nan;
    m.rec_top_x = m.rec_top_y = m.rec_bottom_x = m.rec_bottom_y = nan;
  } else {
    m.tracking_status = kCameraTrackingStatusActive;
    m.tracking_mode = kCameraTrackingModeRectangle;
    m.point_x = t.point_x;
    m.point_y = t.point_y;
    m.radius = t.radius;
    m.rec_top_x = t.top_x;
    m.rec_top_y = t.top_y;
    m.rec_bottom_x = t.bottom_x;
    m.rec_bottom_y = t.bottom_y;
  }
  return m;
}

FcuStatus FcuProtocol::publish_target(const TargetImageStatus& t) { return send(tracking_status_message(t)); }

FcuStatus FcuProtocol::publish_track_debug(std::uint32_t track_id, float x, float y, float z) {
  DebugVect m;
  m.time_usec = static_cast<std::uint64_t>(clock_.now_ns() / rt::kNsPerUs);
  m.x = x;
  m.y = y;
  m.z = z;
  std::snprintf(m.name, sizeof m.name, "trk%u", static_cast<unsigned>(track_id % 10000000u));
  return send(m);
}

FcuStatus FcuProtocol::send_statustext(std::uint8_t severity, const char* text) {
  StatusText m;
  m.severity = severity;
  std::snprintf(m.text, sizeof m.text, "%s", text != nullptr ? text : "");
  return send(m);
}

FcuStatus FcuProtocol::request_offboard() {
  if (!cfg_.allow_mode_switch) return FcuStatus::kNotPermitted;
  if (link_state_ != LinkState::kAlive) return FcuStatus::kNotConnected;
  float p[7] = {static_cast<float>(kMavModeFlagCustomModeEnabled), 0, 0, 0, 0, 0, 0};
  if (hb_.kind == AutopilotKind::kPx4) {
    p[1] = static_cast<float>(kPx4MainModeOffboard);  // main mode; param3 sub mode 0
  } else if (hb_.kind == AutopilotKind::kArduPilot) {
    p[1] = static_cast<float>(kArduCopterModeGuided);
  } else {
    return FcuStatus::kNotConnected;
  }
  return send_command(kMavCmdDoSetMode, p);
}

FcuStatus FcuProtocol::request_custom_mode(std::uint32_t mode, std::uint32_t sub_mode) {
  if (!cfg_.allow_mode_switch) return FcuStatus::kNotPermitted;
  if (link_state_ != LinkState::kAlive) return FcuStatus::kNotConnected;
  const float p[7] = {static_cast<float>(kMavModeFlagCustomModeEnabled), static_cast<float>(mode),
                      static_cast<float>(sub_mode), 0, 0, 0, 0};
  return send_command(kMavCmdDoSetMode, p);
}

FcuStatus FcuProtocol::request_arm(bool arm) {
  if (!cfg_.allow_arm) return FcuStatus::kNotPermitted;
  const float p[7] = {arm ? 1.0f : 0.0f, 0, 0, 0, 0, 0, 0};
  return send_command(kMavCmdComponentArmDisarm, p);
}

}  // namespace kestrel::hal::mavlink
