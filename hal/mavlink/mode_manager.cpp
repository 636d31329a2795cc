#include "hal/mavlink/mode_manager.h"

#include <cstdio>

namespace kestrel::hal::mavlink {
namespace {

// PX4 custom main modes / AUTO sub modes (px4_custom_mode.h) and ArduCopter mode numbers.
constexpr std::uint32_t kPx4MainAltctl = 2, kPx4MainPosctl = 3, kPx4MainAuto = 4;
constexpr std::uint32_t kPx4AutoLoiter = 3;
constexpr std::uint32_t kCopterAltHold = 2, kCopterLoiter = 5, kCopterPosHold = 16;

}  // namespace

const char* to_string(StopMode m) {
  switch (m) {
    case StopMode::kNone: return "none";
    case StopMode::kLoiter: return "loiter";
    case StopMode::kPosition: return "position";
    case StopMode::kAltitude: return "altitude";
  }
  return "?";
}

const char* to_string(ModePhase p) {
  switch (p) {
    case ModePhase::kIdle: return "idle";
    case ModePhase::kStreaming: return "streaming";
    case ModePhase::kRequesting: return "requesting";
    case ModePhase::kArming: return "arming";
    case ModePhase::kInControl: return "in control";
    case ModePhase::kFailed: return "failed";
    case ModePhase::kHolding: return "holding";
    case ModePhase::kHandover: return "handover";
  }
  return "?";
}

bool ModeManager::stream_ready(std::int64_t now_ns) const {
  return stream_start_ns_ >= 0 && now_ns - stream_start_ns_ >= cfg_.stream_before_ns;
}

void ModeManager::fail(const char* what, std::uint8_t ack) {
  ++stats_.failures;
  char msg[50];
  if (ack == 255) {
    std::snprintf(msg, sizeof msg, "Kestrel: %s not confirmed", what);
  } else {
    std::snprintf(msg, sizeof msg, "Kestrel: %s failed (ack %u)", what, static_cast<unsigned>(ack));
  }
  (void)fcu_.send_statustext(kMavSeverityError, msg);
}

bool ModeManager::sent(FcuStatus s, std::uint32_t& counter, std::int64_t now) {
  if (s != FcuStatus::kOk) return false;
  ++counter;
  ++tries_;
  deadline_ns_ = now + cfg_.confirm_timeout_ns;
  return true;
}

void ModeManager::confirmed(std::uint32_t& counter) {
  ++counter;
  phase_ = ModePhase::kInControl;
  tries_ = 0;
}

FcuStatus ModeManager::request_stop_mode() {
  const AutopilotKind kind = fcu_.heartbeat().kind;
  std::uint32_t mode = 0, sub = 0;
  switch (cfg_.on_stop) {
    case StopMode::kNone: return FcuStatus::kNotPermitted;
    case StopMode::kLoiter:
      mode = kind == AutopilotKind::kPx4 ? kPx4MainAuto : kCopterLoiter;
      sub = kind == AutopilotKind::kPx4 ? kPx4AutoLoiter : 0;
      break;
    case StopMode::kPosition: mode = kind == AutopilotKind::kPx4 ? kPx4MainPosctl : kCopterPosHold; break;
    case StopMode::kAltitude: mode = kind == AutopilotKind::kPx4 ? kPx4MainAltctl : kCopterAltHold; break;
  }
  if (kind == AutopilotKind::kUnknown) return FcuStatus::kNotConnected;
  return fcu_.request_custom_mode(mode, sub);
}

void ModeManager::step(std::int64_t now, bool engaged, bool setpoint_sent) {
  // Setpoint stream age: restarts after a gap longer than one period at min_rate_hz.
  const auto max_gap = static_cast<std::int64_t>(1e9 / (cfg_.min_rate_hz > 0 ? cfg_.min_rate_hz : 2.0f));
  if (setpoint_sent) {
    if (last_sp_ns_ < 0 || now - last_sp_ns_ > max_gap) stream_start_ns_ = now;
    last_sp_ns_ = now;
  } else if (last_sp_ns_ >= 0 && now - last_sp_ns_ > max_gap) {
    stream_start_ns_ = -1;
  }

  if (engaged) {
    if (!was_engaged_ || phase_ == ModePhase::kIdle || phase_ == ModePhase::kHolding ||
        phase_ == ModePhase::kHandover) {
      phase_ = ModePhase::kStreaming;  // a new engagement: fresh tries
      tries_ = 0;
    }
    was_engaged_ = true;
    switch (phase_) {
      case ModePhase::kStreaming:
        if (in_offboard()) {
          phase_ = ModePhase::kInControl;
        } else if (cfg_.allow_mode_switch && stream_ready(now) && fcu_.fcu_alive()) {
          tries_ = 0;
          if (sent(fcu_.request_offboard(), stats_.mode_requests, now)) phase_ = ModePhase::kRequesting;
        }
        break;
      case ModePhase::kRequesting:
        if (in_offboard()) {
          confirmed(stats_.mode_confirmed);
        } else if (now >= deadline_ns_) {
          if (tries_ >= cfg_.max_tries) {
            fail(fcu_.heartbeat().kind == AutopilotKind::kArduPilot ? "GUIDED" : "OFFBOARD", fcu_.last_mode_ack());
            phase_ = ModePhase::kFailed;
          } else if (stream_ready(now)) {
            (void)sent(fcu_.request_offboard(), stats_.mode_requests, now);
          }
        }
        break;
      case ModePhase::kInControl:
        if (!in_offboard()) {
          // The pilot (or a failsafe) took the vehicle out of OFFBOARD/GUIDED: never fight it.
          phase_ = ModePhase::kFailed;
          (void)fcu_.send_statustext(kMavSeverityWarning, "Kestrel: autopilot left OFFBOARD/GUIDED");
        } else if (cfg_.allow_arm && !armed()) {
          tries_ = 0;
          if (sent(fcu_.request_arm(true), stats_.arm_requests, now)) phase_ = ModePhase::kArming;
        }
        break;
      case ModePhase::kArming:
        if (armed()) {
          confirmed(stats_.arm_confirmed);
        } else if (now >= deadline_ns_) {
          if (tries_ >= cfg_.max_tries) {
            fail("arming", fcu_.last_arm_ack());
            phase_ = ModePhase::kFailed;
          } else {
            (void)sent(fcu_.request_arm(true), stats_.arm_requests, now);
          }
        }
        break;
      case ModePhase::kFailed:
        if (in_offboard()) phase_ = ModePhase::kInControl;  // the pilot switched it: fly
        break;
      default: break;
    }
    return;
  }

  // Stopped.
  if (!was_engaged_) {
    phase_ = ModePhase::kIdle;
    return;
  }
  if (!in_offboard()) {
    if (phase_ == ModePhase::kHandover) ++stats_.handover_confirmed;
    phase_ = ModePhase::kIdle;
    was_engaged_ = false;
    return;
  }
  if (phase_ != ModePhase::kHolding && phase_ != ModePhase::kHandover) {
    phase_ = ModePhase::kHolding;
    tries_ = 0;
    if (cfg_.allow_mode_switch && cfg_.on_stop != StopMode::kNone &&
        sent(request_stop_mode(), stats_.handover_requests, now)) {
      phase_ = ModePhase::kHandover;
    }
    return;
  }
  if (phase_ == ModePhase::kHandover && now >= deadline_ns_) {
    if (tries_ >= cfg_.max_tries) {
      fail("mode handover", fcu_.last_mode_ack());
      phase_ = ModePhase::kHolding;  // keeps the hold streaming while OFFBOARD/GUIDED lasts
    } else {
      (void)sent(request_stop_mode(), stats_.handover_requests, now);
    }
  }
}

}  // namespace kestrel::hal::mavlink
