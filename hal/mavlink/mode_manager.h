// Mode switching and arming on the autopilot, done the way PX4 and ArduPilot expect it:
//  - Engaged (the follow state machine commands the vehicle): once setpoints have streamed for
//    stream_before_ns (1 s) at >= min_rate_hz (2 Hz; PX4 refuses OFFBOARD otherwise), and the
//    config allows it, request OFFBOARD (PX4 custom main mode 6) or GUIDED (ArduCopter mode 4)
//    with MAV_CMD_DO_SET_MODE; success is what the autopilot's HEARTBEAT custom_mode says, not
//    the COMMAND_ACK. No confirmation within confirm_timeout_ns: retried, at most max_tries
//    requests; then a STATUSTEXT names the failure and no further request is made until the
//    next engagement. Arming (allow_arm) likewise, confirmed from the HEARTBEAT's armed flag.
//  - Stopped (disengaged, or held after a loss timed out) while the autopilot is still in
//    OFFBOARD/GUIDED: keep_streaming() is true, so the application keeps sending the hold
//    setpoint (PX4 would otherwise fire its offboard-loss failsafe); with allow_mode_switch and
//    an on_stop mode, that mode is requested (same retries) and streaming ends once the
//    HEARTBEAT shows the autopilot out of OFFBOARD/GUIDED.
// Bounded work per step(); no heap.
#pragma once
#include <cstdint>

#include "hal/mavlink/fcu_protocol.h"

namespace kestrel::hal::mavlink {

// The autopilot mode to hand over to when following stops (PX4 / ArduCopter):
// kLoiter AUTO.LOITER / LOITER, kPosition POSCTL / POSHOLD, kAltitude ALTCTL / ALT_HOLD.
enum class StopMode : std::uint8_t { kNone, kLoiter, kPosition, kAltitude };
const char* to_string(StopMode m);

struct ModeConfig {
  bool allow_mode_switch = false;
  bool allow_arm = false;
  StopMode on_stop = StopMode::kLoiter;
  std::int64_t stream_before_ns = 1 * rt::kNsPerS;  // setpoints streamed before OFFBOARD is asked
  float min_rate_hz = 2;                            // slower than this: the stream restarts
  std::int64_t confirm_timeout_ns = 1500 * rt::kNsPerMs;  // per request, from the HEARTBEAT
  int max_tries = 3;
};

enum class ModePhase : std::uint8_t {
  kIdle,        // not engaged, not streaming
  kStreaming,   // engaged, streaming setpoints; waiting for the stream age (or for the pilot)
  kRequesting,  // OFFBOARD/GUIDED requested, waiting for the HEARTBEAT
  kArming,      // arm requested, waiting for the HEARTBEAT
  kInControl,   // the autopilot is in OFFBOARD/GUIDED (and armed if allow_arm)
  kFailed,      // gave up this engagement (a STATUSTEXT said why); setpoints still stream
  kHolding,     // stopped, autopilot still in OFFBOARD/GUIDED: the hold keeps streaming
  kHandover,    // stopped, on_stop mode requested, hold streaming until the HEARTBEAT shows it
};
const char* to_string(ModePhase p);

struct ModeStats {
  std::uint32_t mode_requests = 0, arm_requests = 0, handover_requests = 0;
  std::uint32_t mode_confirmed = 0, arm_confirmed = 0, handover_confirmed = 0;
  std::uint32_t failures = 0;
};

class ModeManager {
 public:
  ModeManager(FcuProtocol& fcu, const ModeConfig& cfg) : fcu_(fcu), cfg_(cfg) {}

  // Once per control cycle, after the setpoint of this cycle was handed to the FCU protocol.
  // engaged: the follow state machine is acquiring / following / braking after a loss.
  // setpoint_sent: a setpoint went out in this cycle (FcuStatus::kOk).
  void step(std::int64_t now_ns, bool engaged, bool setpoint_sent);

  // Stopped but the autopilot still flies Kestrel's setpoints: send the hold.
  bool keep_streaming() const { return phase_ == ModePhase::kHolding || phase_ == ModePhase::kHandover; }
  ModePhase phase() const { return phase_; }
  const ModeStats& stats() const { return stats_; }
  // Setpoints have streamed long and fast enough for a mode request.
  bool stream_ready(std::int64_t now_ns) const;

 private:
  bool in_offboard() const { return fcu_.fcu_alive() && fcu_.heartbeat().offboard; }
  bool armed() const { return fcu_.heartbeat().armed; }
  void fail(const char* what, std::uint8_t ack);
  FcuStatus request_stop_mode();
  // A request that went out (kOk) counts a try and opens its confirmation window.
  bool sent(FcuStatus s, std::uint32_t& counter, std::int64_t now);
  void confirmed(std::uint32_t& counter);  // -> kInControl

  FcuProtocol& fcu_;
  ModeConfig cfg_;
  ModePhase phase_ = ModePhase::kIdle;
  ModeStats stats_;
  int tries_ = 0;
  std::int64_t deadline_ns_ = 0;
  std::int64_t stream_start_ns_ = -1, last_sp_ns_ = -1;
  bool was_engaged_ = false;
};

}  // namespace kestrel::hal::mavlink
