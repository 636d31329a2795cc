// The flight recorder's file I/O is off the real-time path: with a writer that takes 250 ms per
// chunk (a slow or stalled disk), the Application, in real time on the POSIX clock, keeps its
// attitude fresh and keeps following; the recorder task only hands over to the writer thread.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "tests/app/app_rig.h"

using namespace kestrel;

namespace {

void slow_disk(void*) { std::this_thread::sleep_for(std::chrono::milliseconds(250)); }

}  // namespace

TEST_CASE("a slow recorder writer does not stop following (real time)", "[app][recorder][realtime]") {
  const std::string dir = std::filesystem::temp_directory_path() / "kestrel_slow_writer";
  std::filesystem::remove_all(dir);
  rt::PosixClock clock;
  test::MemoryLink link;
  test::RigCamera camera(clock, 320, 240, /*target=*/true);
  test::RigAutopilot ap{link};
  test::RigRangefinder range(clock);
  app::AppConfig cfg;
  cfg.camera.width = 320;
  cfg.camera.height = 240;
  cfg.auto_engage = true;
  cfg.recorder.enabled = true;
  cfg.recorder.dir = dir;
  cfg.recorder.sync = false;
  cfg.recorder.flush_kib = 256;
  cfg.recorder.ring_mib = 64;
  app::apply_mount(cfg);
  app::AppHal h;
  h.camera = &camera;
  h.fcu_link = &link;
  h.clock = &clock;
  h.rangefinder = &range;
  h.on_recorder_write = &slow_disk;
  auto a = std::make_unique<app::Application>(cfg, h);
  std::string err;
  REQUIRE(a->init(err));
  int frames = 0, stale = 0, controlled = 0;
  std::int64_t max_att_age = 0;
  const std::int64_t start = clock.now_ns();
  const std::int64_t end = start + 3 * rt::kNsPerS;
  bool engaged = false;
  while (clock.now_ns() < end) {
    ap.step(clock.now_ns());
    (void)a->executive().run_minor_frame();
    const std::int64_t now = clock.now_ns();
    if (!engaged && now - start > rt::kNsPerS / 2) {
      a->engage(now);
      engaged = true;
    }
    if (!engaged) continue;
    ++frames;
    if (a->setpoint().reason == algo::SetpointReason::kAttitudeStale) ++stale;
    if (a->follow_status().state != algo::FollowState::kIdle) ++controlled;
    const auto& att = a->fcu().attitude();
    if (att.valid && now - att.rx_ns > max_att_age) max_att_age = now - att.rx_ns;
  }
  const auto writes = a->recorder()->stats().bytes_written;
  (void)a->stop_recording();
  INFO("minor frames " << frames << ", attitude stale in " << stale << ", engaged in " << controlled
                        << ", oldest attitude " << max_att_age / 1000 << " us");
  // 300 minor frames in 2.5 s at 120 Hz; a loaded host skips some. A loop blocked by the disk
  // for 250 ms every 100 ms runs only a fraction of them. Wall-clock pacing: not meaningful
  // under qemu-user, where the loop itself runs tens of times slower.
  if (std::getenv("KESTREL_UNDER_EMULATOR") != nullptr) {
    WARN("under emulation: minor frames " << frames << " (the >= 150 of 300 check needs the real CPU)");
    std::filesystem::remove_all(dir);
    return;
  }
  REQUIRE(frames >= 150);
  REQUIRE(max_att_age < 100 * rt::kNsPerMs);  // attitude_max_age_s: never stale
  REQUIRE(stale * 50 <= frames);         // attitude stale in at most 2 % of the minor frames
  REQUIRE(controlled * 2 >= frames);     // engaged for most of the run
  REQUIRE(writes > 0);                   // the writer did write meanwhile
  std::filesystem::remove_all(dir);
}
