// kestrel-bench mavlink: cost of the MAVLink link per message. Times (median / p99 over
// repetitions of a 2000-frame batch, seeded mixed telemetry: ATTITUDE_QUATERNION,
// HIGHRES_IMU, LOCAL_POSITION_NED, DISTANCE_SENSOR, HEARTBEAT):
//   encode      LinkEncoder::encode per frame
//   parse       Parser::parse per frame (clean stream)
//   parse_noisy Parser::parse per frame with 5 % of frames damaged (drop / bit flip)
//   fcu_cycle   one FcuProtocol::poll_rx() + send_setpoint() + step_tx() with 8 frames in
//   tfmini      TfminiParser::push per 9-byte frame
//   --json        one JSON object per stage line
//   --seed N      input seed (default 1)
//   --reps N      repetitions (default 50)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "app/bench/bench.h"
#include "hal/linux/tfmini_parser.h"
#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"
#include "rtos_shim/containers/ring_buffer.h"

namespace kestrel::bench {
namespace {

using namespace hal::mavlink;
using SteadyClock = std::chrono::steady_clock;

struct Stats {
  std::vector<double> v;
  double q(double p) const {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s.empty() ? 0 : s[std::min(s.size() - 1, static_cast<std::size_t>(p * (s.size() - 1) + 0.5))];
  }
};

void report(bool json, const char* stage, const Stats& ns, const char* unit) {
  if (json) {
    std::printf("{\"bench\":\"mavlink\",\"stage\":\"%s\",\"n\":%zu,\"median_ns\":%.1f,\"p99_ns\":%.1f,\"per\":\"%s\"}\n",
                stage, ns.v.size(), ns.q(0.5), ns.q(0.99), unit);
  } else {
    std::printf("%-12s median %8.1f ns  p99 %8.1f ns  per %s\n", stage, ns.q(0.5), ns.q(0.99), unit);
  }
}

std::size_t encode_one(std::mt19937& rng, LinkEncoder& enc, std::uint8_t* out) {
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  switch (rng() % 5) {
    case 0: {
      AttitudeQuaternion m;
      m.q1 = u(rng), m.q2 = u(rng), m.rollspeed = u(rng), m.time_boot_ms = rng();
      return enc.encode(m, out, kMaxFrameLen);
    }
    case 1: {
      HighresImu m;
      m.xacc = u(rng), m.zacc = -9.8f, m.xgyro = u(rng), m.time_usec = rng(), m.fields_updated = 0x1FF;
      return enc.encode(m, out, kMaxFrameLen);
    }
    case 2: {
      LocalPositionNed m;
      m.x = u(rng), m.z = -10, m.vx = u(rng), m.time_boot_ms = rng();
      return enc.encode(m, out, kMaxFrameLen);
    }
    case 3: {
      DistanceSensor m;
      m.current_distance = static_cast<std::uint16_t>(rng() % 1000), m.max_distance = 1200, m.orientation = 25;
      return enc.encode(m, out, kMaxFrameLen);
    }
    default: {
      Heartbeat m;
      m.type = 2, m.autopilot = 12;
      return enc.encode(m, out, kMaxFrameLen);
    }
  }
}

class MemLink final : public hal::FcuLink {
 public:
  hal::LinkStatus read(std::uint8_t* b, std::size_t cap, std::size_t& n) override {
    n = std::min(cap, len_ - pos_);
    std::memcpy(b, data_ + pos_, n);
    pos_ += n;
    return hal::LinkStatus::kOk;
  }
  hal::LinkStatus write(const std::uint8_t*, std::size_t len, std::size_t& n) override {
    n = len;
    return hal::LinkStatus::kOk;
  }
  void set(const std::uint8_t* d, std::size_t n) { data_ = d, len_ = n, pos_ = 0; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t len_ = 0, pos_ = 0;
};

int run(int argc, char** argv) {
  const bench::CommonArgs args = bench::parse_common(argc, argv);
  const bool json = args.json;
  const int reps = args.reps;
  const std::uint32_t seed = args.seed;
  constexpr int kFrames = 2000;
  std::mt19937 rng(seed);
  LinkEncoder enc(1, 1);
  std::vector<std::uint8_t> clean, noisy;
  std::uint8_t buf[kMaxFrameLen];
  for (int i = 0; i < kFrames; ++i) {
    const std::size_t n = encode_one(rng, enc, buf);
    clean.insert(clean.end(), buf, buf + n);
    std::vector<std::uint8_t> f(buf, buf + n);
    if (rng() % 40 == 0) f.erase(f.begin() + static_cast<long>(rng() % n));
    else if (rng() % 40 == 0) f[rng() % n] ^= 0x10;
    noisy.insert(noisy.end(), f.begin(), f.end());
  }
  Stats s_enc, s_parse, s_noisy, s_fcu, s_tf;
  volatile std::size_t sink = 0;
  for (int r = 0; r < reps; ++r) {
    std::mt19937 g(seed + static_cast<std::uint32_t>(r));
    auto t0 = SteadyClock::now();
    for (int i = 0; i < kFrames; ++i) sink = sink + encode_one(g, enc, buf);
    s_enc.v.push_back(std::chrono::duration<double, std::nano>(SteadyClock::now() - t0).count() / kFrames);
    for (int pass = 0; pass < 2; ++pass) {
      const auto& data = pass == 0 ? clean : noisy;
      Parser p;
      std::size_t frames = 0;
      t0 = SteadyClock::now();
      p.parse(data.data(), data.size(), [&](const Frame& f) { frames += f.len; });
      const double ns = std::chrono::duration<double, std::nano>(SteadyClock::now() - t0).count() / kFrames;
      (pass == 0 ? s_parse : s_noisy).v.push_back(ns);
      sink = sink + frames;
    }
  }
  // FCU protocol cycle: 8 telemetry frames in, one setpoint out, heartbeat bookkeeping.
  {
    rt::VirtualClock clock(0);
    MemLink link;
    FcuConfig cfg;
    cfg.system_id = 1;
    cfg.dry_run = false;
    auto fcu = std::make_unique<FcuProtocol>(link, clock, cfg);
    Heartbeat hb;
    hb.type = 2, hb.autopilot = 12;
    const std::size_t hn = encode(hb, 1, 1, 0, buf, sizeof buf);
    link.set(buf, hn);
    fcu->poll_rx();
    SetpointInput sp;
    sp.mode = SetpointMode::kAcceleration;
    constexpr int kCycles = 2000;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = SteadyClock::now();
      std::size_t off = 0;
      for (int c = 0; c < kCycles; ++c) {
        std::size_t len = 0, k = 0;
        while (k < 8) {  // next 8 frames of the clean stream (wrap around)
          if (off + 12 > clean.size()) off = 0;
          const std::size_t fl = 12 + clean[off + 1];
          len += fl;
          off += fl;
          ++k;
        }
        link.set(clean.data() + off - len, len);
        fcu->poll_rx();
        (void)fcu->send_setpoint(sp);
        fcu->step_tx();
        clock.advance_ns(10 * rt::kNsPerMs);
      }
      s_fcu.v.push_back(std::chrono::duration<double, std::nano>(SteadyClock::now() - t0).count() / kCycles);
    }
  }
  {
    std::vector<std::uint8_t> tf;
    for (int i = 0; i < kFrames; ++i) {
      std::uint8_t f[9] = {0x59, 0x59, static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng() % 5), 0xE8, 0x03, 0xC8, 0x08, 0};
      unsigned s = 0;
      for (int k = 0; k < 8; ++k) s += f[k];
      f[8] = static_cast<std::uint8_t>(s);
      tf.insert(tf.end(), f, f + 9);
    }
    for (int r = 0; r < reps; ++r) {
      hal::linux_hal::TfminiParser p;
      const auto t0 = SteadyClock::now();
      for (std::uint8_t b : tf) sink = sink + (p.push(b) ? 1u : 0u);
      s_tf.v.push_back(std::chrono::duration<double, std::nano>(SteadyClock::now() - t0).count() / kFrames);
    }
  }
  report(json, "encode", s_enc, "frame");
  report(json, "parse", s_parse, "frame");
  report(json, "parse_noisy", s_noisy, "frame");
  report(json, "fcu_cycle", s_fcu, "cycle (8 frames in, 1 setpoint out)");
  report(json, "tfmini", s_tf, "frame");
  return sink == 0xFFFFFFFF ? 1 : 0;
}

}  // namespace

KESTREL_BENCH(mavlink, "MAVLink encode/parse, FCU protocol cycle, TFmini parse (ns per item)", run);

}  // namespace kestrel::bench
