// Kestrel as a systemd service: the Application's health task feeds the watchdog through
// app/service's ServiceNotifier only while the loop makes progress. The notify socket is a real
// AF_UNIX datagram socket (tests/support/notify_receiver.h) standing in for systemd.
#include <catch2/catch.hpp>

#include <memory>
#include <string>
#include <vector>

#include "app/core/application.h"
#include "app/service/service_notifier.h"
#include "tests/app/app_rig.h"
#include "tests/support/notify_receiver.h"

using namespace kestrel;

namespace {

// The rig camera, optionally hanging in grab() for stall_ns of the (virtual) clock each call:
// a vision task that overruns every frame, as a wedged camera driver or a runaway front end does.
class StallingCamera final : public hal::Camera {
 public:
  StallingCamera(rt::VirtualClock& clock, int w, int h) : clock_(clock), inner_(clock, w, h, false) {}
  hal::CameraStatus grab(hal::FrameBuffer& out, std::int64_t t) override {
    clock_.advance_ns(stall_ns);
    return inner_.grab(out, t);
  }
  hal::CameraInfo info() const override { return inner_.info(); }
  const char* last_error() const override { return inner_.last_error(); }
  std::int64_t stall_ns = 0;

 private:
  rt::VirtualClock& clock_;
  test::RigCamera inner_;
};

struct ServiceRig {
  rt::VirtualClock clock{1'000'000'000};
  test::MemoryLink link;
  StallingCamera camera{clock, 640, 480};
  test::RigAutopilot ap{link};
  test::NotifyReceiver systemd{false};
  app::ServiceNotifier service;
  std::unique_ptr<app::Application> app;
  bool ok = false;

  ServiceRig() {
    app::AppConfig cfg;
    cfg.fcu.dry_run = true;
    cfg.camera.width = 640;
    cfg.camera.height = 480;
    app::AppHal h;
    h.camera = &camera;
    h.fcu_link = &link;
    h.clock = &clock;
    h.on_health = &app::ServiceNotifier::on_health;
    h.hook_ctx = &service;
    app = std::make_unique<app::Application>(cfg, h);
    std::string err;
    ok = service.open(systemd.address.c_str()) == hal::linux_hal::NotifyStatus::kOk && app->init(err);
    if (!ok) FAIL_CHECK("init: " << err);
  }
  // Runs until the clock has advanced by s seconds.
  void run_s(double s) {
    const std::int64_t end = clock.now_ns() + static_cast<std::int64_t>(s * 1e9);
    while (clock.now_ns() < end) {
      ap.step(clock.now_ns());
      (void)app->executive().run_minor_frame();
    }
  }
  std::vector<std::string> received() {
    std::vector<std::string> v;
    for (std::string m = systemd.take(); !m.empty(); m = systemd.take()) v.push_back(m);
    return v;
  }
};

int count_prefix(const std::vector<std::string>& v, const std::string& p) {
  int n = 0;
  for (const auto& m : v) n += m.rfind(p, 0) == 0 ? 1 : 0;
  return n;
}

}  // namespace

TEST_CASE("service: READY once, then WATCHDOG=1 with the follow state every second while the loop runs") {
  ServiceRig r;
  REQUIRE(r.ok);
  r.service.ready();
  r.run_s(5.0);
  const auto m = r.received();
  REQUIRE(!m.empty());
  CHECK(m.front().rfind("READY=1\n", 0) == 0);
  const int pings = count_prefix(m, "WATCHDOG=1\n");
  CHECK(pings >= 4);
  CHECK(pings <= 6);
  for (const auto& s : m)
    if (s.rfind("WATCHDOG=1\n", 0) == 0) CHECK(s.find("STATUS=Kestrel: idle") != std::string::npos);
  r.app->engage(r.clock.now_ns());
  r.run_s(2.0);
  const auto m2 = r.received();
  CHECK(count_prefix(m2, "WATCHDOG=1\nSTATUS=Kestrel: acquire") >= 1);
}

TEST_CASE("service: a loop whose control task is starved stops the watchdog pings, and they resume after") {
  ServiceRig r;
  REQUIRE(r.ok);
  r.run_s(3.0);
  REQUIRE(count_prefix(r.received(), "WATCHDOG=1\n") >= 2);
  // The fault: every vision run hangs for 20 ms (2.4 minor frames). The executive skips the frames
  // it slept through, so the control task (phase 1) never runs again, while the health task
  // (phase 2) still runs once a second: it must not tell systemd the loop is alive.
  r.camera.stall_ns = 20'000'000;
  r.run_s(1.0);  // the report at the fault's start may still see the runs before it
  (void)r.received();
  r.run_s(6.0);
  const auto stalled = r.received();
  CHECK(count_prefix(stalled, "WATCHDOG=1") == 0);
  CHECK(count_prefix(stalled, "STATUS=Kestrel: loop stalled") >= 4);  // the health task did run
  // Fault cleared: pings resume.
  r.camera.stall_ns = 0;
  r.run_s(3.0);
  CHECK(count_prefix(r.received(), "WATCHDOG=1\n") >= 2);
}

TEST_CASE("service: a vision task that hangs every run stops every notification") {
  ServiceRig r;
  REQUIRE(r.ok);
  r.run_s(2.0);
  REQUIRE(count_prefix(r.received(), "WATCHDOG=1\n") >= 1);
  // Each vision run blocks for 3 s (a driver call that does not return in time): the executive
  // wakes up on the next vision frame each time, control and health never run.
  r.camera.stall_ns = 3'000'000'000;
  r.run_s(1.0);
  (void)r.received();
  r.run_s(15.0);
  CHECK(r.received().empty());
}
