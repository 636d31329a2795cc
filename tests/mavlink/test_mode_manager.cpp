// ModeManager against a scripted autopilot on an in-memory link: bounded retries and a
// STATUSTEXT when OFFBOARD is never confirmed, arming confirmed from the HEARTBEAT, no request
// without allow_mode_switch, no request before the setpoint stream is 1 s old, and a pilot
// taking the vehicle out of OFFBOARD is never fought.
#include <catch2/catch.hpp>

#include <memory>
#include <string>
#include <vector>

#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/mode_manager.h"
#include "tests/mavlink/fake_link.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;

namespace {

// A PX4-like autopilot that answers DO_SET_MODE / ARM_DISARM with `result` and changes its
// mode / armed state only when told to accept.
struct ScriptedFcu {
  bool accept_mode = true, accept_arm = true;
  std::uint32_t custom_mode = 3u << 16;  // POSCTL
  bool armed = false;
  int mode_cmds = 0, arm_cmds = 0;
  std::vector<std::string> statustexts;
};

struct Rig {
  std::unique_ptr<test::FakeLink> link = std::make_unique<test::FakeLink>();
  rt::VirtualClock clock{0};
  std::unique_ptr<FcuProtocol> fcu;
  std::unique_ptr<ModeManager> mode;
  LinkEncoder ap{1, 1};
  Parser wire;
  ScriptedFcu s;
  std::int64_t first_mode_cmd_ns = -1;

  Rig(bool allow_mode, bool allow_arm) {
    FcuConfig fc;
    fc.dry_run = false;
    fc.allow_mode_switch = allow_mode;
    fc.allow_arm = allow_arm;
    fcu = std::make_unique<FcuProtocol>(*link, clock, fc);
    ModeConfig mc;
    mc.allow_mode_switch = allow_mode;
    mc.allow_arm = allow_arm;
    mode = std::make_unique<ModeManager>(*fcu, mc);
  }
  template <typename M>
  void send(const M& m) {
    std::uint8_t b[kMaxFrameLen];
    link->inject(b, ap.encode(m, b, sizeof b));
  }
  void autopilot(std::int64_t now) {
    std::uint8_t b[4096];
    std::size_t n;
    while ((n = link->take(b, sizeof b)) > 0) {
      wire.parse(b, n, [&](const Frame& f) {
        if (f.msgid == StatusText::kId) s.statustexts.emplace_back(f.as<StatusText>().text);
        if (f.msgid != CommandLong::kId) return;
        const auto c = f.as<CommandLong>();
        CommandAck a;
        a.command = c.command;
        a.target_system = f.sysid;
        a.target_component = f.compid;
        if (c.command == kMavCmdDoSetMode) {
          ++s.mode_cmds;
          if (first_mode_cmd_ns < 0) first_mode_cmd_ns = now;
          a.result = s.accept_mode ? kMavResultAccepted : kMavResultDenied;
          if (s.accept_mode) s.custom_mode = static_cast<std::uint32_t>(c.param2) << 16;
        } else if (c.command == kMavCmdComponentArmDisarm) {
          ++s.arm_cmds;
          a.result = s.accept_arm ? kMavResultAccepted : kMavResultDenied;
          if (s.accept_arm) s.armed = c.param1 > 0.5f;
        }
        send(a);
      });
    }
  }
  // 120 Hz loop; setpoints at 30 Hz from `stream_from_s`; autopilot HEARTBEAT at 2 Hz.
  void run(double s_total, bool engaged, double stream_from_s = 0) {
    const std::int64_t t0 = clock.now_ns();
    for (int i = 0; i < static_cast<int>(s_total * 120); ++i) {
      const std::int64_t now = clock.now_ns();
      if (i % 60 == 0) {
        Heartbeat hb;
        hb.type = 2;
        hb.autopilot = kMavAutopilotPx4;
        hb.custom_mode = s.custom_mode;
        hb.base_mode = static_cast<std::uint8_t>(kMavModeFlagCustomModeEnabled | (s.armed ? kMavModeFlagSafetyArmed : 0));
        send(hb);
      }
      fcu->poll_rx();
      if (i % 4 == 0) {
        bool sent = false;
        if (engaged && now - t0 >= static_cast<std::int64_t>(stream_from_s * 1e9)) {
          SetpointInput sp;
          sp.mode = SetpointMode::kVelocityYawRate;
          sent = fcu->send_setpoint(sp) == FcuStatus::kOk;
        }
        mode->step(now, engaged, sent);
      }
      fcu->step_tx();
      autopilot(now);
      clock.advance_ns(8'333'333);
    }
  }
};

}  // namespace

TEST_CASE("OFFBOARD refused: bounded retries, then one STATUSTEXT and no more requests", "[fcu][mode]") {
  Rig r(true, false);
  r.s.accept_mode = false;
  r.run(20.0, true);
  CHECK(r.s.mode_cmds == 3);
  CHECK(r.mode->stats().mode_requests == 3);
  CHECK(r.mode->phase() == ModePhase::kFailed);
  REQUIRE(r.s.statustexts.size() == 1);
  CHECK(r.s.statustexts[0] == "Kestrel: OFFBOARD failed (ack 2)");
}

TEST_CASE("The first request waits for 1 s of setpoints; arming is confirmed from the HEARTBEAT", "[fcu][mode]") {
  Rig r(true, true);
  r.run(6.0, true, 2.0);  // link up at once, setpoints from 2 s
  REQUIRE(r.first_mode_cmd_ns >= 0);
  CHECK(r.first_mode_cmd_ns >= 3'000'000'000);
  CHECK(r.s.mode_cmds == 1);
  CHECK(r.s.arm_cmds == 1);
  CHECK(r.s.armed);
  CHECK(r.mode->phase() == ModePhase::kInControl);
  CHECK(r.mode->stats().arm_confirmed == 1);
  // The pilot switches to POSCTL: Kestrel says so once and does not switch back.
  r.s.custom_mode = 3u << 16;
  r.run(5.0, true);
  CHECK(r.s.mode_cmds == 1);
  CHECK(r.mode->phase() == ModePhase::kFailed);
  CHECK(r.s.statustexts.size() == 1);
}

TEST_CASE("Without allow_mode_switch nothing is requested; the pilot's OFFBOARD is flown", "[fcu][mode]") {
  Rig r(false, false);
  r.run(4.0, true);
  CHECK(r.s.mode_cmds == 0);
  CHECK(r.mode->phase() == ModePhase::kStreaming);
  r.s.custom_mode = 6u << 16;
  r.run(1.0, true);
  CHECK(r.mode->phase() == ModePhase::kInControl);
  // Stopped in OFFBOARD without permission to switch: the hold keeps streaming.
  r.run(1.0, false);
  CHECK(r.mode->phase() == ModePhase::kHolding);
  CHECK(r.mode->keep_streaming());
  CHECK(r.s.mode_cmds == 0);
}
