// The Application end to end on in-memory HAL fakes: a procedural camera and a scripted
// autopilot speaking real MAVLink bytes. Asserts what a flight controller would see.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "algo/camera/camera_model.h"
#include "app/core/application.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"
#include "tests/app/app_rig.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;
namespace mav = kestrel::hal::mavlink;

namespace {

// The camera, byte pipe and autopilot fakes are tests/app/app_rig.h's (shared with
// tests/replay and kestrel-bench executive).
using MemoryLink = test::MemoryLink;
using Autopilot = test::RigAutopilot;

struct Outgoing {
  int heartbeats = 0, setpoints = 0, holds = 0, nonfinite = 0, acks_accepted = 0, tracking_status = 0;
  int camera_heartbeats = 0;  // Kestrel's camera component (GCS side)
  std::uint16_t last_mask = 0;
};

Outgoing decode(const std::vector<std::uint8_t>& bytes) {
  Outgoing o;
  mav::Parser p;
  p.parse(bytes.data(), bytes.size(), [&](const mav::Frame& f) {
    if (f.compid == 100 && f.msgid == mav::Heartbeat::kId) ++o.camera_heartbeats;
    if (f.compid == 100 && f.msgid == 275) ++o.tracking_status;
    if (f.compid != mav::kMavCompIdOnboardComputer) return;
    if (f.msgid == mav::Heartbeat::kId) ++o.heartbeats;
    if (f.msgid == mav::CommandAck::kId && f.as<mav::CommandAck>().result == mav::kMavResultAccepted) ++o.acks_accepted;
    if (f.msgid == mav::SetPositionTargetLocalNed::kId) {
      const auto sp = f.as<mav::SetPositionTargetLocalNed>();
      ++o.setpoints;
      o.last_mask = sp.type_mask;
      const float v[] = {sp.vx, sp.vy, sp.vz, sp.afx, sp.afy, sp.afz, sp.yaw_rate};
      for (float x : v) o.nonfinite += std::isfinite(x) ? 0 : 1;
      if (sp.type_mask == mav::kTypeMaskVelocityYawRate && sp.vx == 0 && sp.vy == 0 && sp.vz == 0 && sp.yaw_rate == 0) ++o.holds;
    }
  });
  return o;
}

// A MAV_CMD_USER_1 (start following) to Kestrel from system `sysid`, component 190.
void start_follow_from(MemoryLink& link, std::uint8_t sysid) {
  mav::CommandLong c;
  c.command = mav::kMavCmdUser1;
  c.target_system = 1;
  c.target_component = mav::kMavCompIdOnboardComputer;
  mav::LinkEncoder gcs(sysid, 190);
  std::uint8_t buf[300];
  const std::size_t n = gcs.encode(c, buf, sizeof buf);
  link.to_kestrel.insert(link.to_kestrel.end(), buf, buf + n);
}

struct Rig {
  rt::VirtualClock clock{1'000'000'000};
  MemoryLink link;
  test::RigCamera camera{clock, 640, 480, /*target=*/false};
  Autopilot ap{link};
  std::unique_ptr<app::Application> app;

  explicit Rig(bool dry_run) {
    app::AppConfig cfg;
    cfg.fcu.dry_run = dry_run;
    cfg.camera.width = 640;
    cfg.camera.height = 480;
    app::AppHal h;
    h.camera = &camera;
    h.fcu_link = &link;
    h.clock = &clock;
    app = std::make_unique<app::Application>(cfg, h);
    std::string err;
    ok = app->init(err);
    if (!ok) FAIL_CHECK("init: " << err);
  }
  bool ok = false;
  void run_s(double s) {
    const auto frames = static_cast<std::uint64_t>(s * 120);
    for (std::uint64_t i = 0; i < frames; ++i) {
      ap.step(clock.now_ns());
      (void)app->executive().run_minor_frame();
    }
  }
};

}  // namespace

TEST_CASE("dry run: heartbeats and telemetry go out, never a setpoint, even when engaged") {
  Rig r(true);
  REQUIRE(r.ok);
  r.run_s(1.0);
  r.app->engage(r.clock.now_ns());
  r.run_s(3.0);
  const Outgoing o = decode(r.link.from_kestrel);
  REQUIRE(o.heartbeats >= 3);
  REQUIRE(o.camera_heartbeats >= 3);
  REQUIRE(o.tracking_status == 0);  // CAMERA_TRACKING_IMAGE_STATUS only when a GCS asks for it
  REQUIRE(o.setpoints == 0);
  REQUIRE(r.app->counters().frames >= 110);
  REQUIRE(r.app->executive().totals().frames_skipped == 0);
}

TEST_CASE("engaged without a target: finite hold setpoints (zero velocity, zero yaw rate) at >= 10 Hz") {
  Rig r(false);
  REQUIRE(r.ok);
  r.run_s(1.0);
  REQUIRE(decode(r.link.from_kestrel).setpoints == 0);  // idle sends nothing
  r.app->engage(r.clock.now_ns());
  r.run_s(2.0);
  const Outgoing o = decode(r.link.from_kestrel);
  REQUIRE(o.setpoints >= 20);
  REQUIRE(o.holds == o.setpoints);
  REQUIRE(o.nonfinite == 0);
  REQUIRE(o.last_mask == mav::kTypeMaskVelocityYawRate);
}

TEST_CASE("NaN or stale attitude from the FCU gives holds, never a NaN on the wire") {
  Rig r(false);
  REQUIRE(r.ok);
  r.run_s(0.5);
  r.app->engage(r.clock.now_ns());
  r.ap.nan_attitude = true;
  r.run_s(1.0);
  r.ap.nan_attitude = false;
  r.ap.send_attitude = false;  // stale
  r.run_s(1.0);
  const Outgoing o = decode(r.link.from_kestrel);
  REQUIRE(o.setpoints >= 20);
  REQUIRE(o.nonfinite == 0);
  REQUIRE(o.holds == o.setpoints);
}

TEST_CASE("a ground command starts following and is acknowledged") {
  Rig r(false);
  REQUIRE(r.ok);
  r.run_s(1.0);
  REQUIRE(r.app->follow_status().state == algo::FollowState::kIdle);
  start_follow_from(r.link, 255);
  r.run_s(0.5);
  REQUIRE(r.app->follow_status().state != algo::FollowState::kIdle);
  REQUIRE(decode(r.link.from_kestrel).acks_accepted >= 1);
  REQUIRE(r.app->counters().commands == 1);
}

TEST_CASE("a command from a sender not on the allow-list is refused and logged") {
  Rig r(false);
  REQUIRE(r.ok);
  r.run_s(1.0);
  start_follow_from(r.link, 77);
  r.link.from_kestrel.clear();
  r.run_s(1.5);  // past a health report
  REQUIRE(r.app->follow_status().state == algo::FollowState::kIdle);
  REQUIRE(r.app->counters().commands == 0);
  std::string logged;
  mav::Parser p;
  p.parse(r.link.from_kestrel.data(), r.link.from_kestrel.size(), [&](const mav::Frame& f) {
    if (f.msgid == mav::StatusText::kId) logged += std::string(f.as<mav::StatusText>().text) + "\n";
  });
  REQUIRE(logged.find("refused cmd 31010 from 77: sender not allowed (1)") != std::string::npos);
}

TEST_CASE("the whole loop runs allocation-free after init") {
  Rig r(false);
  REQUIRE(r.ok);
  r.run_s(1.0);  // warm-up: first frames, stream requests
  r.app->engage(r.clock.now_ns());
  kestrel::test::AllocGuard guard;
  r.run_s(3.0);
  const auto n = guard.count();
  guard.disarm();
  REQUIRE(n == 0);
  REQUIRE(r.app->counters().frames >= 110);
}

TEST_CASE("the task table is feasible and matches the documented rates") {
  const auto& t = app::Application::task_table();
  REQUIRE(rt::feasible(t, app::kMinorUs));
  REQUIRE(std::string(t[1].name) == "vision");
  REQUIRE(t[1].period == 4);  // 30 Hz at a 120 Hz minor frame
}

TEST_CASE("init refuses a camera whose size differs from the configuration") {
  rt::VirtualClock clock;
  test::RigCamera cam(clock, 320, 240, /*target=*/false);
  app::AppConfig cfg;  // 640 x 480
  app::AppHal h;
  h.camera = &cam;
  h.clock = &clock;
  app::Application a(cfg, h);
  std::string err;
  REQUIRE_FALSE(a.init(err));
  REQUIRE(err.find("320x240") != std::string::npos);
}
