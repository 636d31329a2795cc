// FcuClockSync: FCU sample times mapped onto Kestrel's clock through the minimum-delay offset.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <random>

#include "hal/mavlink/fcu_clock_sync.h"

using kestrel::hal::mavlink::FcuClockSync;

namespace {
constexpr std::int64_t kMs = 1'000'000;
}

TEST_CASE("Clock sync: random transport delay, the mapped time is within the minimum delay", "[fcu][sync]") {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> lat(3 * kMs, 11 * kMs);  // UART + polling
  const std::int64_t offset = 123'456 * kMs;                            // local = fcu + offset
  FcuClockSync s;
  double rx_err = 0, map_err = 0;
  int n = 0;
  for (int i = 0; i < 3000; ++i) {  // 60 s at 50 Hz
    const std::int64_t t_fcu = 20 * kMs * i;
    const std::int64_t t_rx = t_fcu + offset + lat(rng);
    const std::int64_t t = s.to_local(t_fcu, t_rx);
    REQUIRE(t <= t_rx);
    REQUIRE(t >= t_fcu + offset);  // never earlier than the true time
    if (i >= 50) {
      rx_err += static_cast<double>(t_rx - (t_fcu + offset));
      map_err += static_cast<double>(t - (t_fcu + offset));
      ++n;
    }
  }
  rx_err /= n;
  map_err /= n;
  INFO("mean stamp error: reception " << rx_err / kMs << " ms, mapped " << map_err / kMs << " ms");
  REQUIRE(rx_err > 6 * kMs);
  REQUIRE(map_err < 3.3 * kMs);  // min delay 3 ms + the drift allowance between good samples
  REQUIRE(s.restarts() == 1);
}

TEST_CASE("Clock sync: follows a drifting FCU clock both ways", "[fcu][sync]") {
  for (const double ppm : {-100.0, 100.0}) {
    FcuClockSync s;
    std::int64_t worst = 0;
    for (int i = 0; i < 30000; ++i) {  // 600 s at 50 Hz, constant 2 ms delay
      const std::int64_t t_local = 20 * kMs * i;
      const std::int64_t t_fcu = t_local + static_cast<std::int64_t>(static_cast<double>(t_local) * ppm * 1e-6);
      const std::int64_t t_rx = t_local + 2 * kMs;
      const std::int64_t t = s.to_local(t_fcu, t_rx);
      REQUIRE(t <= t_rx);
      if (i > 10) worst = std::max(worst, std::abs(t - t_local));
    }
    INFO(ppm << " ppm: worst error " << static_cast<double>(worst) / kMs << " ms");
    REQUIRE(worst <= 2 * kMs + kMs / 10);  // the 2 ms delay itself, plus < 0.1 ms
    REQUIRE(s.restarts() == 1);
  }
}

TEST_CASE("Clock sync: an FCU reboot or a time jump restarts it", "[fcu][sync]") {
  FcuClockSync s;
  REQUIRE_FALSE(s.synced());
  for (int i = 0; i < 100; ++i) (void)s.to_local(500'000 * kMs + 20 * kMs * i, 1000 * kMs + 20 * kMs * i + 2 * kMs);
  REQUIRE(s.restarts() == 1);
  // Reboot: the FCU's boot time starts again near 0.
  const std::int64_t rx = 1000 * kMs + 20 * kMs * 100 + 2 * kMs;
  const std::int64_t t = s.to_local(5 * kMs, rx);
  REQUIRE(s.restarts() == 2);
  REQUIRE(t == rx);  // first sample after a restart: its reception time
  REQUIRE(s.to_local(25 * kMs, rx + 20 * kMs) == rx + 20 * kMs);
  // A sample that would map later than its reception is clamped.
  REQUIRE(s.to_local(45 * kMs, rx + 30 * kMs) <= rx + 30 * kMs);
  s.reset();
  REQUIRE_FALSE(s.synced());
}
