// Height PID: sign, outlier rejection, terrain step, hold on invalid readings, derivative on
// measurement, anti-windup.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "algo/control/height_controller.h"

using namespace kestrel::algo;

namespace {
constexpr float kDt = 1.0f / 30.0f;
constexpr std::int64_t kDtNs = 33'333'333;

// Vertical point mass; returns the height after `seconds`.
struct VSim {
  float h = 6.0f, v = 0.0f;  // up positive
  void step(float a_up, float dt) {
    v += a_up * dt;
    h += v * dt;
  }
};
}  // namespace

TEST_CASE("height PID climbs to the setpoint in accel and velocity mode") {
  for (int mode = 0; mode < 2; ++mode) {
    HeightParams p;
    HeightController hc;
    hc.set_params(p);
    hc.reset();
    VSim s;
    std::int64_t t = 0;
    float first = 0;
    for (int i = 0; i < 30 * 20; ++i) {
      t += kDtNs;
      REQUIRE(hc.update({s.h, t, true}, 1.0f, t) == HeightSampleStatus::kAccepted);
      const float u = hc.command(mode ? OutputMode::kVelocity : OutputMode::kAccel, kDt, false);
      if (i == 0) first = u;
      if (mode) {
        s.v = u;
        s.h += u * kDt;
      } else {
        s.step(u, kDt);
      }
      REQUIRE(std::fabs(u) <= (mode ? p.vel.out_max : p.accel.out_max) * 1.0001f);
    }
    CHECK(first > 0.0f);  // below the setpoint: climb (up positive, NED z negative)
    CHECK(std::fabs(s.h - p.height_sp_m) < 0.1f);
  }
}

TEST_CASE("outliers are rejected and held; a persistent step is accepted") {
  HeightParams p;
  HeightController hc;
  hc.set_params(p);
  hc.reset();
  std::int64_t t = 0;
  for (int i = 0; i < 30; ++i) {
    t += kDtNs;
    hc.update({10.0f, t, true}, 1.0f, t);
  }
  const float u_before = hc.command(OutputMode::kAccel, kDt, false);
  t += kDtNs;
  CHECK(hc.update({2.0f, t, true}, 1.0f, t) == HeightSampleStatus::kOutlier);  // spike
  CHECK(hc.height_m() == Approx(10.0f));
  t += kDtNs;
  CHECK(hc.update({10.0f, t, true}, 1.0f, t) == HeightSampleStatus::kAccepted);
  CHECK(std::fabs(hc.command(OutputMode::kAccel, kDt, false) - u_before) < 0.01f);
  // Same timestamp twice: not a new sample.
  CHECK(hc.update({10.0f, t, true}, 1.0f, t) == HeightSampleStatus::kNoNewSample);
  // Invalid readings.
  t += kDtNs;
  CHECK(hc.update({NAN, t, true}, 1.0f, t) == HeightSampleStatus::kInvalid);
  t += kDtNs;
  CHECK(hc.update({10.0f, t, false}, 1.0f, t) == HeightSampleStatus::kInvalid);
  t += kDtNs;
  CHECK(hc.update({p.range_max_m + 1.0f, t, true}, 1.0f, t) == HeightSampleStatus::kInvalid);
  CHECK(hc.command(OutputMode::kAccel, kDt, true) == 0.0f);  // hold
  // Terrain step of +3 m (a 3 m box under the vehicle -> the range drops to 7 m).
  int accepted_at = -1;
  for (int i = 0; i < 20; ++i) {
    t += kDtNs;
    if (hc.update({7.0f, t, true}, 1.0f, t) == HeightSampleStatus::kAccepted && accepted_at < 0) accepted_at = i;
  }
  CHECK(accepted_at == p.max_rejects);
  CHECK(hc.height_m() == Approx(7.0f));
}

TEST_CASE("derivative on measurement: no kick when the setpoint changes; damping on motion") {
  HeightParams p;
  HeightController hc;
  hc.set_params(p);
  std::int64_t t = 0;
  for (int i = 0; i < 30; ++i) {
    t += kDtNs;
    hc.update({10.0f, t, true}, 1.0f, t);
  }
  CHECK(std::fabs(hc.command(OutputMode::kAccel, kDt, false)) < 1e-3f);
  p.height_sp_m = 11.0f;
  hc.set_params(p);
  CHECK(hc.command(OutputMode::kAccel, kDt, false) == Approx(p.accel.kp * 1.0f).epsilon(0.01));
  // Climbing at 1 m/s exactly at the setpoint: the D term opposes the motion.
  for (int i = 0; i < 60; ++i) {
    t += kDtNs;
    hc.update({11.0f + 1.0f * static_cast<float>(i + 1) * kDt - 1.0f, t, true}, 1.0f, t);
  }
  CHECK(hc.height_rate_mps() == Approx(1.0f).epsilon(0.05));
}

TEST_CASE("anti-windup: integrator bounded, saturation recovers at once") {
  HeightParams p;
  HeightController hc;
  hc.set_params(p);
  std::int64_t t = 0;
  // Stuck far below the setpoint for a minute (e.g. the vehicle cannot climb).
  for (int i = 0; i < 30 * 60; ++i) {
    t += kDtNs;
    hc.update({2.0f, t, true}, 1.0f, t);
    REQUIRE(hc.command(OutputMode::kAccel, kDt, false) <= p.accel.out_max);
  }
  // Now above the setpoint by 1 m: the output must go negative immediately (bounded windup).
  for (int i = 0; i < 10; ++i) {
    t += kDtNs;
    hc.update({11.0f, t, true}, 1.0f, t);
  }
  CHECK(hc.command(OutputMode::kAccel, kDt, false) < 0.0f);
}
