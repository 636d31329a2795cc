// TFmini-S/Plus frame parser and driver: decoding, validity rules, resync after garbage and a
// bad checksum (including a false 0x59 0x59 inside a frame), driver timestamps via the Clock.
#include <catch2/catch.hpp>

#include <memory>
#include <random>
#include <vector>

#include "hal/linux/tfmini.h"
#include "hal/linux/tfmini_parser.h"
#include "tests/mavlink/fake_link.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;
using namespace kestrel::hal::linux_hal;

namespace {
std::vector<std::uint8_t> frame(std::uint16_t dist, std::uint16_t strength, std::uint16_t temp_raw = 2248) {
  std::vector<std::uint8_t> f = {0x59, 0x59,
                                 static_cast<std::uint8_t>(dist), static_cast<std::uint8_t>(dist >> 8),
                                 static_cast<std::uint8_t>(strength), static_cast<std::uint8_t>(strength >> 8),
                                 static_cast<std::uint8_t>(temp_raw), static_cast<std::uint8_t>(temp_raw >> 8), 0};
  unsigned s = 0;
  for (int i = 0; i < 8; ++i) s += f[static_cast<std::size_t>(i)];
  f[8] = static_cast<std::uint8_t>(s);
  return f;
}
std::vector<TfminiReading> feed(TfminiParser& p, const std::vector<std::uint8_t>& bytes) {
  std::vector<TfminiReading> out;
  for (std::uint8_t b : bytes) {
    if (p.push(b)) out.push_back(p.reading());
  }
  return out;
}
}  // namespace

TEST_CASE("TFmini frames decode distance, strength, temperature", "[tfmini]") {
  TfminiParser p;
  const auto r = feed(p, frame(345, 2000, 2248));
  REQUIRE(r.size() == 1);
  REQUIRE(r[0].distance_cm == 345);
  REQUIRE(r[0].strength == 2000);
  REQUIRE(r[0].temperature_c == Approx(2248 / 8.0 - 256));
  REQUIRE(r[0].valid);
}

TEST_CASE("TFmini validity: weak signal, saturation, no return, out of range", "[tfmini]") {
  TfminiParser p(1200);
  REQUIRE_FALSE(feed(p, frame(345, 99))[0].valid);       // strength < 100
  REQUIRE(feed(p, frame(345, 100))[0].valid);
  REQUIRE_FALSE(feed(p, frame(345, 65535))[0].valid);    // overexposed
  REQUIRE_FALSE(feed(p, frame(0xFFFF, 500))[0].valid);   // TFmini-S "-1"
  REQUIRE_FALSE(feed(p, frame(0, 500))[0].valid);        // TFmini Plus no return
  REQUIRE_FALSE(feed(p, frame(1201, 500))[0].valid);     // beyond max range
  REQUIRE(p.stats().invalid_readings == 5);
}

TEST_CASE("TFmini parser resyncs after garbage and bad checksums", "[tfmini]") {
  TfminiParser p;
  std::vector<std::uint8_t> s = {0x00, 0x59, 0x13, 0x59};
  auto bad = frame(0x5959, 300);  // distance bytes look like a header
  bad[8] ^= 0xFF;
  s.insert(s.end(), bad.begin(), bad.end());
  const auto a = frame(200, 300);
  s.insert(s.end(), a.begin(), a.end());
  auto bad2 = frame(100, 300);
  bad2[3] ^= 0x01;
  s.insert(s.end(), bad2.begin(), bad2.end());
  const auto b = frame(201, 300);
  s.insert(s.end(), b.begin(), b.end());
  const auto r = feed(p, s);
  REQUIRE(r.size() == 2);
  REQUIRE(r[0].distance_cm == 200);
  REQUIRE(r[1].distance_cm == 201);
  REQUIRE(p.stats().bad_checksum >= 2);
}

TEST_CASE("TFmini parser finds every intact frame in a randomly damaged stream", "[tfmini]") {
  std::mt19937 rng(99);
  TfminiParser p;
  std::vector<std::uint8_t> s;
  std::vector<std::uint16_t> want;
  for (int i = 0; i < 2000; ++i) {
    const std::uint16_t d = static_cast<std::uint16_t>(10 + rng() % 1100);
    auto f = frame(d, static_cast<std::uint16_t>(100 + rng() % 5000));
    const unsigned dmg = rng() % 10;
    if (dmg == 0) {
      f.erase(f.begin() + static_cast<long>(rng() % 9));
    } else if (dmg == 1) {
      f[rng() % 9] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    } else {
      want.push_back(d);
    }
    s.insert(s.end(), f.begin(), f.end());
  }
  const auto r = feed(p, s);
  std::vector<std::uint16_t> got;
  for (const auto& x : r) got.push_back(x.distance_cm);
  REQUIRE(got == want);
}

TEST_CASE("TFmini driver serves the newest reading with reception time", "[tfmini]") {
  auto link = std::make_unique<test::FakeLink>();
  rt::VirtualClock clock(5 * rt::kNsPerS);
  Tfmini tf(*link, clock);
  hal::RangeSample r;
  REQUIRE(tf.latest(r) == hal::SensorStatus::kNoData);
  const auto f1 = frame(150, 800);
  const auto f2 = frame(152, 800);
  link->inject(f1.data(), f1.size());
  link->inject(f2.data(), f2.size());
  REQUIRE_NO_ALLOC(tf.poll());
  REQUIRE(tf.latest(r) == hal::SensorStatus::kOk);
  REQUIRE(r.valid);
  REQUIRE(r.distance_m == Approx(1.52f));
  REQUIRE(r.t_ns == 5 * rt::kNsPerS);
  REQUIRE(r.seq == 2);
  REQUIRE(r.max_m == Approx(12.0f));
  const auto f3 = frame(5, 800);  // 5 cm: below the 0.1 m minimum
  link->inject(f3.data(), f3.size());
  tf.poll();
  REQUIRE(tf.latest(r) == hal::SensorStatus::kOk);
  REQUIRE_FALSE(r.valid);
}
