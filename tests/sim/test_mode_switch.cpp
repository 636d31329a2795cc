// Mode switching against the simulated autopilots (hal/sim SimFcu, PX4 and ArduCopter
// flavours) over the simulated UART: Kestrel's FcuProtocol + ModeManager stream setpoints,
// request OFFBOARD / GUIDED only after 1 s of streaming, confirm it from the HEARTBEAT, and on
// stop keep streaming the hold until the autopilot is handed over to on_stop (LOITER) - the
// offboard-loss failsafe never fires.
#include <catch2/catch.hpp>

#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/mode_manager.h"
#include "hal/sim/simulator.h"

using namespace kestrel::hal::sim;
namespace mv = kestrel::hal::mavlink;

namespace {

SimConfig config(SimAutopilot ap) {
  SimConfig c;
  c.seed = 5;
  c.world.seed = 5;
  c.world.ground_size_m = 100;
  c.world.texel_m = 0.08;
  c.start_pos_ned = Eigen::Vector3d(0, 0, -15);
  c.fcu.autopilot = ap;
  c.fcu.auto_offboard = false;  // nobody flips the mode switch: Kestrel must request it
  return c;
}

struct Rig {
  Simulator sim;
  std::unique_ptr<mv::FcuProtocol> fcu;
  std::unique_ptr<mv::ModeManager> mode;
  std::int64_t t = 0;
  std::int64_t first_request_ns = -1;
  std::int64_t stream_start_ns = -1;

  Rig(SimAutopilot ap, mv::StopMode on_stop) {
    REQUIRE(sim.init(config(ap), nullptr));
    mv::FcuConfig fc;
    fc.dry_run = false;
    fc.allow_mode_switch = true;
    fcu = std::make_unique<mv::FcuProtocol>(sim.companion_link(), sim.clock(), fc);
    mv::ModeConfig mc;
    mc.allow_mode_switch = true;
    mc.on_stop = on_stop;
    mode = std::make_unique<mv::ModeManager>(*fcu, mc);
  }
  // Runs the 120 Hz loop for `s` seconds; setpoints at 30 Hz while engaged (or while the mode
  // manager says the hold must keep streaming), like the Application's control task.
  void run(double s, bool engaged) {
    const auto n = static_cast<int>(s * 120);
    for (int i = 0; i < n; ++i) {
      t += 8'333'333;
      sim.clock().sleep_until_ns(t);
      fcu->poll_rx();
      if (i % 4 == 0) {
        bool sent = false;
        if (engaged || mode->keep_streaming()) {
          mv::SetpointInput sp;
          sp.mode = mv::SetpointMode::kVelocityYawRate;
          sent = fcu->send_setpoint(sp) == mv::FcuStatus::kOk;
          if (sent && stream_start_ns < 0) stream_start_ns = t;
        }
        mode->step(t, engaged, sent);
        if (first_request_ns < 0 && mode->stats().mode_requests > 0) first_request_ns = t;
      }
      fcu->step_tx();
    }
  }
};

}  // namespace

TEST_CASE("PX4: OFFBOARD after 1 s of setpoints, confirmed by HEARTBEAT; stop hands over to LOITER", "[sim][mode]") {
  Rig r(SimAutopilot::kPx4, mv::StopMode::kLoiter);
  r.run(1.0, false);  // link up, no setpoints: nothing requested
  REQUIRE(r.fcu->fcu_alive());
  REQUIRE(r.mode->stats().mode_requests == 0);
  r.run(4.0, true);
  CHECK(r.first_request_ns - r.stream_start_ns >= 1'000'000'000);
  CHECK(r.sim.fcu().mode() == FcuMode::kOffboard);
  CHECK(r.mode->phase() == mv::ModePhase::kInControl);
  CHECK(r.mode->stats().mode_requests == 1);
  CHECK(r.mode->stats().mode_confirmed == 1);
  CHECK(r.fcu->heartbeat().offboard);
  // Stop: the hold keeps streaming until the autopilot reports AUTO.LOITER (main 4, sub 3).
  r.run(4.0, false);
  CHECK(r.sim.fcu().mode() == FcuMode::kHold);
  CHECK(r.sim.fcu().custom_mode() == ((4u << 16) | (3u << 24)));
  CHECK(r.fcu->heartbeat().custom_mode == ((4u << 16) | (3u << 24)));
  CHECK(r.mode->phase() == mv::ModePhase::kIdle);
  CHECK(r.mode->stats().handover_requests == 1);
  CHECK(r.mode->stats().handover_confirmed == 1);
  CHECK(r.sim.fcu().stats().hold_fallbacks == 0);  // the offboard-loss failsafe never fired
  CHECK_FALSE(r.mode->keep_streaming());
}

TEST_CASE("PX4, on_stop none: after stop the hold streams as long as the autopilot stays in OFFBOARD", "[sim][mode]") {
  Rig r(SimAutopilot::kPx4, mv::StopMode::kNone);
  r.run(3.0, true);
  REQUIRE(r.sim.fcu().mode() == FcuMode::kOffboard);
  const auto before = r.sim.fcu().stats().setpoints_vel;
  r.run(5.0, false);
  CHECK(r.sim.fcu().mode() == FcuMode::kOffboard);
  CHECK(r.sim.fcu().stats().hold_fallbacks == 0);
  CHECK(r.sim.fcu().stats().setpoints_vel - before >= 140);  // 30 Hz x 5 s, minus link latency
  CHECK(r.mode->phase() == mv::ModePhase::kHolding);
  CHECK(r.mode->stats().handover_requests == 0);
}

TEST_CASE("ArduCopter: GUIDED (mode 4) requested and confirmed; stop hands over to LOITER (5)", "[sim][mode]") {
  Rig r(SimAutopilot::kArduCopter, mv::StopMode::kLoiter);
  r.run(4.0, true);
  CHECK(r.fcu->heartbeat().kind == mv::AutopilotKind::kArduPilot);
  CHECK(r.first_request_ns - r.stream_start_ns >= 1'000'000'000);
  CHECK(r.sim.fcu().mode() == FcuMode::kOffboard);
  CHECK(r.sim.fcu().custom_mode() == 4u);
  CHECK(r.mode->phase() == mv::ModePhase::kInControl);
  r.run(4.0, false);
  CHECK(r.sim.fcu().custom_mode() == 5u);
  CHECK(r.mode->phase() == mv::ModePhase::kIdle);
  CHECK(r.mode->stats().handover_confirmed == 1);
}
