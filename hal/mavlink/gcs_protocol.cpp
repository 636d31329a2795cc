#include "hal/mavlink/gcs_protocol.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace kestrel::hal::mavlink {
namespace {

bool in01(float v) { return v >= 0.0f && v <= 1.0f; }  // false for NaN

CommandLong from_int(const CommandInt& i) {
  CommandLong c;
  c.param1 = i.param1;
  c.param2 = i.param2;
  c.param3 = i.param3;
  c.param4 = i.param4;
  c.param5 = static_cast<float>(i.x);
  c.param6 = static_cast<float>(i.y);
  c.param7 = i.z;
  c.command = i.command;
  c.target_system = i.target_system;
  c.target_component = i.target_component;
  return c;
}

void copy_name(std::uint8_t (&dst)[32], const char* s) {
  for (std::size_t i = 0; i < 32; ++i) dst[i] = 0;
  for (std::size_t i = 0; i < 32 && s[i] != '\0'; ++i) dst[i] = static_cast<std::uint8_t>(s[i]);
}

}  // namespace

GcsProtocol::GcsProtocol(FcuProtocol& fcu, const rt::Clock& clock, const GcsConfig& cfg, FcuLink* udp)
    : fcu_(fcu), clock_(clock), cfg_(cfg), udp_(udp), enc_(0, cfg.camera_component_id) {
  next_hb_ns_ = clock_.now_ns();
  fcu_.set_observer(this);
}

GcsProtocol::~GcsProtocol() { fcu_.set_observer(nullptr); }

void GcsProtocol::write(const std::uint8_t* frame, std::size_t n, Route r) {
  if ((r & kToFcu) != 0) (void)fcu_.send_raw(frame, n);
  if ((r & kToUdp) != 0 && udp_ != nullptr) {
    if (udp_n_ + n > kUdpQueue) {
      ++stats_.udp_tx_dropped;
      return;
    }
    std::memcpy(udp_buf_ + udp_n_, frame, n);
    udp_n_ += n;
  }
}

namespace {
// Length of the MAVLink frame starting at p (whole frames only are ever queued).
std::size_t frame_length(const std::uint8_t* p) {
  if (p[0] == kMagicV2) return kHeaderLenV2 + p[1] + kChecksumLen + ((p[2] & kIflagSigned) ? kSignatureLen : 0);
  return kHeaderLenV1 + p[1] + kChecksumLen;
}
}  // namespace

void GcsProtocol::flush_udp() {
  std::size_t start = 0;
  while (udp_ != nullptr && start < udp_n_) {
    std::size_t end = start, frames = 0;
    while (end < udp_n_ && end - start + frame_length(udp_buf_ + end) <= kDatagram) {
      end += frame_length(udp_buf_ + end);
      ++frames;
    }
    std::size_t w = 0;
    if (udp_->write(udp_buf_ + start, end - start, w) == LinkStatus::kOk && w == end - start) {
      stats_.udp_tx_frames += static_cast<std::uint32_t>(frames);
      ++stats_.udp_datagrams;
    } else {
      stats_.udp_tx_dropped += static_cast<std::uint32_t>(frames);
    }
    start = end;
  }
  udp_n_ = 0;
}

template <typename M>
void GcsProtocol::send(const M& m, Route r) {
  if (fcu_.system_id() == 0) return;  // no vehicle yet
  enc_.set_sysid(fcu_.system_id());
  std::uint8_t buf[kMaxFrameLen];
  const std::size_t n = enc_.encode(m, buf, sizeof buf);
  if (n > 0) write(buf, n, r);
}

void GcsProtocol::poll_rx() {
  if (udp_ == nullptr) return;
  std::uint8_t chunk[2048];
  std::size_t total = 0;
  while (total < kMaxUdpRxPerPoll) {
    std::size_t n = 0;
    if (udp_->read(chunk, sizeof chunk, n) != LinkStatus::kOk || n == 0) break;
    total += n;
    parser_.parse(chunk, n, [this](const Frame& f) {
      ++stats_.udp_rx_frames;
      if (handle(f, kToUdp)) return;
      if (f.msgid == CommandLong::kId) {
        const auto c = f.as<CommandLong>();
        if (c.target_component == kMavCompIdOnboardComputer) {
          fcu_.handle_command_frame(f);  // Kestrel's own commands: the serial path's checks
          return;
        }
      }
      if (fcu_.send_raw(f.raw.data(), f.raw_len) == FcuStatus::kOk) ++stats_.forwarded_to_fcu;
    });
  }
}

void GcsProtocol::on_rx_frame(const Frame& f) {
  const bool mine = handle(f, kToFcu);
  if (!mine && udp_ != nullptr) {
    write(f.raw.data(), f.raw_len, kToUdp);
    ++stats_.forwarded_to_udp;
  }
}

void GcsProtocol::on_tx_frame(std::uint32_t msgid, const std::uint8_t* frame, std::size_t n) {
  // Kestrel's onboard component as the GCS should see it: not its setpoints, not its commands.
  if (udp_ == nullptr || msgid == SetPositionTargetLocalNed::kId || msgid == CommandLong::kId) return;
  write(frame, n, kToUdp);
}

bool GcsProtocol::handle(const Frame& f, Route reply) {
  switch (f.msgid) {
    case CommandLong::kId: return handle_command(f.as<CommandLong>(), f, reply, true);
    case CommandInt::kId: return handle_command(from_int(f.as<CommandInt>()), f, reply, false);
    case ParamRequestList::kId:
    case ParamRequestRead::kId:
    case ParamSet::kId: return handle_param(f, reply);
    default: return false;
  }
}

void GcsProtocol::ack(const CommandLong& c, const Frame& f, Route reply, std::uint8_t result, bool is_long) {
  CommandAck a;
  a.command = c.command;
  a.result = result;
  a.target_system = f.sysid;
  a.target_component = f.compid;
  send(a, reply);
  if (is_long) dedup_.remember(c, f.sysid, f.compid, clock_.now_ns(), result);
  if (result == kMavResultAccepted) {
    ++stats_.commands_accepted;
  } else {
    ++stats_.commands_rejected;
  }
}

bool GcsProtocol::handle_command(const CommandLong& c, const Frame& f, Route reply, bool is_long) {
  const std::uint8_t me = fcu_.system_id();
  if (me == 0 || (c.target_system != me && c.target_system != 0)) return false;
  if (c.target_component != cfg_.camera_component_id) return false;
  // Who may command (CommandGate, fcu.gcs allow-list and signing): a refusal is counted there.
  if (!fcu_.gate_command(f, c.command, c.target_system, c.target_component,
                         static_cast<std::uint8_t>(cfg_.camera_component_id)))
    return true;
  const std::int64_t now = clock_.now_ns();
  if (std::uint8_t prev = 0; is_long && dedup_.retransmission(c, f.sysid, f.compid, now, prev)) {
    ++stats_.retransmissions;
    ack(c, f, reply, prev, is_long);
    return true;
  }
  GroundCommand g;
  g.t_ns = now;
  g.from_sysid = f.sysid;
  g.from_compid = f.compid;
  switch (c.command) {
    case kMavCmdRequestMessage:
    case kMavCmdRequestCameraInformation: {
      const bool info = c.command == kMavCmdRequestCameraInformation ? c.param1 != 0.0f
                                                                     : c.param1 == static_cast<float>(CameraInformation::kId);
      const bool status = c.command == kMavCmdRequestMessage && c.param1 == static_cast<float>(CameraTrackingImageStatus::kId);
      if (!info && !status) {
        ack(c, f, reply, kMavResultUnsupported, is_long);
        return true;
      }
      ack(c, f, reply, kMavResultAccepted, is_long);  // the ack first, then the message
      if (info) send_camera_information(reply);
      if (status) send_status(target_.active, reply);
      return true;
    }
    case kMavCmdSetMessageInterval: {
      if (c.param1 != static_cast<float>(CameraTrackingImageStatus::kId) || !std::isfinite(c.param2) ||
          (c.param2 < 0 && c.param2 != -1.0f)) {
        ack(c, f, reply, c.param1 == static_cast<float>(CameraTrackingImageStatus::kId) ? kMavResultDenied
                                                                                       : kMavResultUnsupported,
            is_long);
        return true;
      }
      status_interval_ns_ = c.param2 < 0    ? 0
                            : c.param2 == 0 ? cfg_.default_status_interval_ns
                                            : static_cast<std::int64_t>(c.param2) * rt::kNsPerUs;
      status_route_ = reply;
      next_status_ns_ = now;
      ack(c, f, reply, kMavResultAccepted, is_long);
      return true;
    }
    case kMavCmdCameraTrackPoint:
      if (!in01(c.param1) || !in01(c.param2)) {
        ack(c, f, reply, kMavResultDenied, is_long);
        return true;
      }
      g.type = GroundCommandType::kSelectAtPoint;
      g.x01 = c.param1;
      g.y01 = c.param2;
      g.engage = true;
      break;
    case kMavCmdCameraTrackRectangle:
      if (!in01(c.param1) || !in01(c.param2) || !in01(c.param3) || !in01(c.param4)) {
        ack(c, f, reply, kMavResultDenied, is_long);
        return true;
      }
      g.type = GroundCommandType::kSelectInBox;  // corners in either order
      g.x01 = std::fmin(c.param1, c.param3);
      g.y01 = std::fmin(c.param2, c.param4);
      g.x1_01 = std::fmax(c.param1, c.param3);
      g.y1_01 = std::fmax(c.param2, c.param4);
      g.engage = true;
      break;
    case kMavCmdCameraStopTracking: g.type = GroundCommandType::kStopFollow; break;
    default: ack(c, f, reply, kMavResultUnsupported, is_long); return true;
  }
  ack(c, f, reply, fcu_.push_command(g) ? kMavResultAccepted : kMavResultTemporarilyRejected, is_long);
  return true;
}

bool GcsProtocol::handle_param(const Frame& f, Route reply) {
  const std::uint8_t me = fcu_.system_id();
  std::uint8_t ts = 0, tc = 0;
  if (f.msgid == ParamRequestList::kId) {
    const auto m = f.as<ParamRequestList>();
    ts = m.target_system;
    tc = m.target_component;
  } else if (f.msgid == ParamRequestRead::kId) {
    const auto m = f.as<ParamRequestRead>();
    ts = m.target_system;
    tc = m.target_component;
  } else {
    const auto m = f.as<ParamSet>();
    ts = m.target_system;
    tc = m.target_component;
  }
  if (params_ == nullptr || me == 0 || (ts != me && ts != 0)) return false;
  const bool exact = tc == cfg_.camera_component_id;
  if (!exact && tc != 0) return false;  // 0: every component answers (and the FCU gets it too)
  // A change of a parameter is a command: the same gate (a broadcast one is allowed only if
  // broadcast commands are).
  if (f.msgid == ParamSet::kId &&
      !fcu_.gate_command(f, 0, ts, exact ? tc : static_cast<std::uint8_t>(cfg_.camera_component_id),
                         static_cast<std::uint8_t>(cfg_.camera_component_id)))
    return exact;
  ParamValue v;
  if (f.msgid == ParamRequestList::kId) {
    params_->request_list();
    list_route_ = reply;
  } else if (f.msgid == ParamRequestRead::kId) {
    if (params_->read(f.as<ParamRequestRead>(), v)) {
      send(v, reply);
      ++stats_.param_values_sent;
    }
  } else if (exact) {
    ParamSetStatus st = ParamSetStatus::kUnknown;
    if (params_->set(f.as<ParamSet>(), v, st)) {
      send(v, reply);
      ++stats_.param_values_sent;
    }
    if (st == ParamSetStatus::kOk) {
      ++stats_.params_set;
    } else {
      ++stats_.params_refused;
      StatusText t;
      t.severity = kMavSeverityWarning;
      const auto m = f.as<ParamSet>();
      std::snprintf(t.text, sizeof t.text, "Kestrel: %s: %s", m.param_id, to_string(st));
      send(t, reply);
    }
  }
  return exact;
}

void GcsProtocol::send_camera_information(Route r) {
  CameraInformation m;
  m.time_boot_ms = static_cast<std::uint32_t>(clock_.now_ns() / rt::kNsPerMs);
  copy_name(m.vendor_name, "Kestrel");
  copy_name(m.model_name, "Kestrel target tracker");
  m.focal_length = std::nanf("");  // not known in mm (the calibration is in pixels)
  m.sensor_size_h = std::nanf("");
  m.sensor_size_v = std::nanf("");
  m.flags = kCameraCapFlagsHasTrackingPoint | kCameraCapFlagsHasTrackingRectangle;
  m.resolution_h = cfg_.image_width;
  m.resolution_v = cfg_.image_height;
  send(m, r);
  ++stats_.camera_info_sent;
}

void GcsProtocol::send_status(bool active, Route r) {
  TargetImageStatus t = target_;
  t.active = active;
  send(tracking_status_message(t), r);
  ++stats_.tracking_status_sent;
}

void GcsProtocol::step_tx() {
  const std::int64_t now = clock_.now_ns();
  if (now >= next_hb_ns_ && fcu_.system_id() != 0) {
    Heartbeat hb;
    hb.type = kMavTypeCamera;
    hb.autopilot = kMavAutopilotInvalid;
    hb.system_status = kMavStateActive;
    send(hb, kToBoth);
    next_hb_ns_ += cfg_.heartbeat_period_ns;
    if (next_hb_ns_ <= now) next_hb_ns_ = now + cfg_.heartbeat_period_ns;
  }
  if (status_interval_ns_ > 0) {
    if (target_.active && now >= next_status_ns_) {
      send_status(true, status_route_);
      status_active_ = true;
      next_status_ns_ += status_interval_ns_;
      if (next_status_ns_ <= now) next_status_ns_ = now + status_interval_ns_;
    } else if (!target_.active && status_active_) {
      send_status(false, status_route_);  // tracking ended: once, so the GCS clears its overlay
      status_active_ = false;
    }
  }
  if (params_ != nullptr) {
    ParamValue v;
    for (int i = 0; i < cfg_.params_per_step && params_->next_list_value(v); ++i) {
      send(v, list_route_);
      ++stats_.param_values_sent;
    }
  }
}

}  // namespace kestrel::hal::mavlink
