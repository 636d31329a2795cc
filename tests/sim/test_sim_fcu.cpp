// hal/sim vehicle, UART, simulated FCU and Simulator: dynamics sanity, hover fallback after
// 1 s without setpoints, UART fault-injection counts and latency, Kestrel's FcuProtocol
// talking to the simulated FCU end to end, SimCamera timing/drops/stalls, determinism per seed.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/sim/simulator.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal::sim;
namespace mv = kestrel::hal::mavlink;

namespace {
SimConfig small_config(std::uint64_t seed) {
  SimConfig c;
  c.seed = seed;
  c.world.seed = seed;
  c.world.ground_size_m = 100;
  c.world.texel_m = 0.08;
  TargetConfig t;
  t.followed = true;
  t.route.kind = RouteKind::kSquare;
  t.route.center_n_m = 20;
  t.route.size_m = 20;
  t.route.start_s = 0.5;
  (void)c.world.targets.push_back(t);
  c.start_pos_ned = Eigen::Vector3d(0, 0, -15);
  return c;
}

void send_accel(kestrel::hal::FcuLink& link, mv::LinkEncoder& enc, float ax, float ay, float az) {
  mv::SetPositionTargetLocalNed m;
  m.type_mask = mv::kTypeMaskAccelOnly;
  m.coordinate_frame = mv::kMavFrameLocalNed;
  m.target_system = 1;
  m.target_component = 1;
  m.afx = ax;
  m.afy = ay;
  m.afz = az;
  std::uint8_t buf[300];
  const std::size_t n = enc.encode(m, buf, sizeof buf);
  std::size_t w = 0;
  REQUIRE(link.write(buf, n, w) == kestrel::hal::LinkStatus::kOk);
  REQUIRE(w == n);
}
}  // namespace

TEST_CASE("vehicle: hover holds height; an acceleration command gives the expected velocity", "[sim][vehicle]") {
  VehicleModel v;
  VehicleState s0;
  s0.p = Eigen::Vector3d(0, 0, -15);
  VehicleParams p;
  p.drag_lin = 0;
  p.drag_quad = 0;
  v.init(p, s0, 1);
  AccelCommand hover;
  hover.use_yaw_rate = true;
  for (int i = 0; i < 5000; ++i) v.step(hover, 0.001);
  CHECK(std::abs(v.state().p.z() + 15) < 0.05);
  CHECK(v.state().v.norm() < 0.05);
  CHECK(v.state().specific_force_b.z() == Approx(-kGravity).margin(0.05));
  AccelCommand north;
  north.accel_ned = Eigen::Vector3d(1.0, 0, 0);
  for (int i = 0; i < 3000; ++i) v.step(north, 0.001);
  // The attitude loop needs ~0.2 s to tilt; after 3 s at 1 m/s^2 the speed is about 2.8 m/s.
  CHECK(v.state().v.x() == Approx(2.8).margin(0.25));
  CHECK(std::abs(v.state().v.z()) < 0.1);
  // The thrust vector (body -z) leans north by atan(a/g).
  const Eigen::Vector3d up = -(v.state().q_nb * Eigen::Vector3d::UnitZ());
  CHECK(std::atan2(up.x(), -up.z()) == Approx(std::atan(1.0 / kGravity)).margin(0.02));
  // Yaw rate command turns at that rate.
  AccelCommand turn;
  turn.yaw_rate_rad_s = 0.5;
  const double y0 = v.yaw_rad();
  for (int i = 0; i < 2000; ++i) v.step(turn, 0.001);
  CHECK(wrap_pi(v.yaw_rad() - y0) == Approx(1.0).margin(0.15));
}

TEST_CASE("vehicle: wind gusts push it around; drag limits speed", "[sim][vehicle]") {
  VehicleModel v;
  VehicleState s0;
  VehicleParams p;
  p.wind_mean = Eigen::Vector3d(3, 0, 0);
  p.gust_sigma_m_s = 1.0;
  v.init(p, s0, 3);
  AccelCommand none;
  double max_dev = 0;
  for (int i = 0; i < 5000; ++i) {
    v.step(none, 0.001);
    max_dev = std::max(max_dev, std::abs(v.state().wind.y()));
  }
  CHECK(v.state().v.x() > 0.5);  // blown downwind
  CHECK(max_dev > 0.1);          // gusts vary the wind
}

TEST_CASE("uart: latency, baud-rate serialization, loss and corruption counts", "[sim][uart]") {
  kestrel::rt::VirtualClock clk;
  SimUart u;
  u.init(clk, 2'000'000, 115200, 5);
  std::uint8_t data[1000];
  for (int i = 0; i < 1000; ++i) data[i] = static_cast<std::uint8_t>(i);
  std::size_t n = 0;
  REQUIRE(u.companion().write(data, 100, n) == kestrel::hal::LinkStatus::kOk);
  REQUIRE(n == 100);
  std::uint8_t got[1000];
  clk.advance_ns(1'900'000);
  REQUIRE(u.fcu().read(got, sizeof got, n) == kestrel::hal::LinkStatus::kOk);
  CHECK(n == 0);  // not before the latency
  clk.advance_ns(2'000'000);  // t = 3.9 ms: latency + ~20 bytes at 86.8 us each
  REQUIRE(u.fcu().read(got, sizeof got, n) == kestrel::hal::LinkStatus::kOk);
  CHECK(n >= 18);
  CHECK(n <= 24);
  std::size_t total = n;
  clk.advance_ns(20'000'000);
  REQUIRE(u.fcu().read(got + total, sizeof got - total, n) == kestrel::hal::LinkStatus::kOk);
  total += n;
  REQUIRE(total == 100);
  CHECK(std::memcmp(got, data, 100) == 0);

  // Fault injection.
  SimUart f;
  f.init(clk, 0, 0, 9);
  f.to_fcu().set_faults(UartFaults{0.1, 0.05});
  std::size_t delivered = 0;
  for (int k = 0; k < 100; ++k) {
    REQUIRE(f.companion().write(data, 1000, n) == kestrel::hal::LinkStatus::kOk);
    REQUIRE(n == 1000);
    std::size_t m = 0;
    REQUIRE(f.fcu().read(got, sizeof got, m) == kestrel::hal::LinkStatus::kOk);
    delivered += m;
  }
  const UartStats& st = f.to_fcu().stats();
  CHECK(st.written == 100000);
  CHECK(st.lost == Approx(10000).margin(500));                // 5 sigma of a binomial(1e5, 0.1)
  CHECK(st.corrupted == Approx(0.9 * 100000 * 0.05).margin(350));
  CHECK(delivered + st.lost == st.written);
  // The other direction is untouched.
  CHECK(f.to_companion().stats().lost == 0);
  // Closed link.
  f.set_closed(true);
  CHECK(f.companion().read(got, 10, n) == kestrel::hal::LinkStatus::kClosed);
}

TEST_CASE("fcu: offboard on setpoints, hover fallback 1 s after they stop", "[sim][fcu]") {
  Simulator sim;
  const char* why = nullptr;
  SimConfig cfg = small_config(11);
  REQUIRE(sim.init(cfg, &why));
  mv::LinkEncoder enc(1, 191);
  auto& link = sim.companion_link();
  std::int64_t t = 0;
  const std::int64_t step = 33'333'333;
  for (int i = 0; i < 60; ++i) {  // 2 s of 1 m/s^2 north at 30 Hz
    send_accel(link, enc, 1.0f, 0.0f, 0.0f);
    t += step;
    sim.advance_to(t);
  }
  CHECK(sim.fcu().mode() == FcuMode::kOffboard);
  CHECK(sim.fcu().stats().setpoints_accel >= 59);
  const double v_north = sim.vehicle().state().v.x();
  CHECK(v_north > 1.4);
  // Stop sending: offboard for 1 s more, then hold.
  const std::int64_t t_stop = sim.fcu().last_setpoint_ns();
  sim.advance_to(t_stop + 950'000'000);
  CHECK(sim.fcu().mode() == FcuMode::kOffboard);
  sim.advance_to(t_stop + 1'050'000'000);
  CHECK(sim.fcu().mode() == FcuMode::kHold);
  CHECK(sim.fcu().stats().hold_fallbacks == 1);
  // Holds: comes to rest near where it was when it fell back, at the same height.
  const double z0 = sim.vehicle().state().p.z();
  sim.advance_to(t_stop + 8'000'000'000);
  CHECK(sim.vehicle().state().v.norm() < 0.15);
  CHECK(std::abs(sim.vehicle().state().p.z() - z0) < 0.3);
}

TEST_CASE("fcu: Kestrel's FcuProtocol talks to the simulated FCU over the faulty UART", "[sim][fcu]") {
  for (double corrupt : {0.0, 0.002}) {
    Simulator sim;
    SimConfig cfg = small_config(12);
    cfg.uart_faults.corrupt_prob = corrupt;
    REQUIRE(sim.init(cfg, nullptr));
    mv::FcuConfig fc;
    fc.dry_run = false;
    mv::FcuProtocol proto(sim.companion_link(), sim.clock(), fc);
    std::int64_t t = 0;
    for (int i = 0; i < 120 * 4; ++i) {  // 4 s at 120 Hz
      t += 8'333'333;
      sim.clock().sleep_until_ns(t);
      proto.poll_rx();
      if (i % 4 == 0) {
        mv::SetpointInput sp;
        sp.mode = mv::SetpointMode::kVelocityYawRate;
        sp.vel_ned_m_s[1] = 1.0f;
        (void)proto.send_setpoint(sp);
      }
      proto.step_tx();
    }
    CHECK(proto.fcu_alive());
    CHECK(proto.heartbeat().kind == mv::AutopilotKind::kPx4);
    CHECK(proto.heartbeat().offboard);
    CHECK(proto.streams_configured());
    CHECK(proto.attitude().valid);
    CHECK(proto.distance().valid);
    CHECK(proto.distance().distance_m == Approx(15).margin(0.3));
    CHECK(sim.fcu().stats().setpoints_vel > 90);  // 120 sent; the first wait for the FCU heartbeat
    CHECK(sim.vehicle().state().v.y() == Approx(1.0).margin(0.15));
    if (corrupt > 0) {
      CHECK(sim.uart().to_companion().stats().corrupted > 0);
      CHECK(proto.rx_stats().bad_crc > 0);  // corruption is caught by the CRC, not delivered
    } else {
      CHECK(proto.rx_stats().bad_crc == 0);
    }
  }
}

TEST_CASE("camera: 30 Hz newest-frame delivery with latency, drops and stalls", "[sim][camera]") {
  Simulator sim;
  SimConfig cfg = small_config(13);
  FaultWindow stall;
  stall.kind = FaultKind::kCameraStall;
  stall.start_s = 1.0;
  stall.duration_s = 0.5;
  (void)cfg.faults.push_back(stall);
  FaultWindow drop;
  drop.kind = FaultKind::kCameraDrop;
  drop.start_s = 2.0;
  drop.duration_s = 1.0;
  drop.value = 0.5;
  (void)cfg.faults.push_back(drop);
  REQUIRE(sim.init(cfg, nullptr));
  static kestrel::hal::StaticFrameBuffer<640, 480> buf;
  std::uint64_t last = 0, gaps_stall = 0, gaps_drop = 0, got = 0;
  std::int64_t t = 0;
  for (int i = 0; i < 120 * 4; ++i) {
    t += 8'333'333;
    sim.advance_to(t);
    const auto st = sim.camera().grab(buf, 0);
    if (st != kestrel::hal::CameraStatus::kOk) continue;
    ++got;
    const auto& v = buf.view();
    CHECK(sim.now_ns() - v.t_ns >= 15'000'000 - 3'000'000);  // latency (minus jitter)
    if (last != 0 && v.frame_counter > last + 1) {
      const double ts = v.t_ns * 1e-9;
      if (ts > 1.0 && ts < 1.7) gaps_stall += v.frame_counter - last - 1;
      if (ts > 2.0 && ts < 3.1) gaps_drop += v.frame_counter - last - 1;
    }
    last = v.frame_counter;
  }
  CHECK(gaps_stall == Approx(15).margin(1));  // 0.5 s at 30 Hz
  CHECK(gaps_drop > 5);
  CHECK(gaps_drop < 25);
  CHECK(got == Approx(4 * 30 - 15 - gaps_drop).margin(2));
  CHECK(sim.stats().fault_activations[static_cast<std::size_t>(FaultKind::kCameraStall)] == 1);
}

TEST_CASE("simulator: same seed -> identical run; different seed -> different; no heap in the loop", "[sim][determinism]") {
  auto run = [](std::uint64_t seed, std::uint64_t& hash, bool guard) {
    auto sim = std::make_unique<Simulator>();
    SimConfig cfg = small_config(seed);
    cfg.vehicle.gust_sigma_m_s = 0.5;
    cfg.uart_faults.loss_prob = 0.001;
    REQUIRE(sim->init(cfg, nullptr));
    mv::LinkEncoder enc(1, 191);
    std::int64_t t = 0;
    sim->advance_to(1);
    kestrel::test::AllocGuard g;
    for (int i = 0; i < 45; ++i) {
      send_accel(sim->companion_link(), enc, 0.3f, 0.2f, 0.0f);
      t += 33'333'333;
      sim->advance_to(t);
    }
    const auto n = g.count();
    g.disarm();
    if (guard) CHECK(n == 0u);
    std::uint64_t h = 1469598103934665603ull;
    const cv::Mat& img = sim->renderer().grey();
    for (int i = 0; i < img.rows * img.cols; ++i) h = (h ^ img.data[i]) * 1099511628211ull;
    const auto& s = sim->vehicle().state();
    for (double d : {s.p.x(), s.p.y(), s.p.z(), s.v.x(), s.q_nb.w()}) {
      std::uint64_t b;
      std::memcpy(&b, &d, 8);
      h = (h ^ b) * 1099511628211ull;
    }
    hash = h;
  };
  std::uint64_t a = 0, b = 0, c = 0;
  run(21, a, true);
  run(21, b, false);
  run(22, c, false);
  CHECK(a == b);
  CHECK(a != c);
}
