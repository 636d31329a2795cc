// Record -> replay: a small deterministic application runs on synthetic live devices through the
// recording decorators; the log is replayed through ReplayHal and the same application must
// produce the same outputs (bit for bit), on every replay, also from a rotated log, and a torn
// log replays its intact prefix.
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>

#include "hal/flightlog/recording_hal.h"
#include "hal/flightlog/replay_hal.h"

using namespace kestrel;
using namespace kestrel::hal;
using namespace kestrel::hal::flightlog;

namespace {

std::string fresh_dir(const std::string& tag) {
  const std::string d = "/tmp/kestrel_replay_" + std::to_string(::getpid()) + "_" + tag;
  if (DIR* h = ::opendir(d.c_str())) {
    while (const dirent* e = ::readdir(h)) {
      const std::string n = e->d_name;
      if (n != "." && n != "..") ::unlink((d + "/" + n).c_str());
    }
    ::closedir(h);
  }
  ::mkdir(d.c_str(), 0755);
  return d;
}

std::uint64_t mix(std::uint64_t h, const void* p, std::size_t n) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

// ---- synthetic live devices, driven by a virtual clock ----
struct SynthCamera final : Camera {
  const rt::Clock& clk;
  std::uint64_t delivered = 0;
  explicit SynthCamera(const rt::Clock& c) : clk(c) {}
  CameraStatus grab(FrameBuffer& out, std::int64_t) override {
    const std::int64_t t = clk.now_ns();
    const std::uint64_t idx = static_cast<std::uint64_t>(t / 33'000'000);  // 30 fps
    if (idx == 17 && delivered != 1000) {  // one failed grab
      delivered = 1000;
      return CameraStatus::kError;
    }
    if (delivered != 1000 && idx + 1 <= delivered) return CameraStatus::kNoFrame;
    if (delivered == 1000 && idx == 17) return CameraStatus::kNoFrame;
    delivered = idx + 1;
    if (!out.layout(40, 30, ChromaLayout::kI420)) return CameraStatus::kBufferTooSmall;
    for (int i = 0; i < 40 * 30; ++i) out.y_mut()[i] = static_cast<std::uint8_t>(i * 7 + idx * 13);
    if (out.view().chroma == ChromaLayout::kI420)
      for (int i = 0; i < 20 * 15; ++i) {
        out.u_mut()[i] = static_cast<std::uint8_t>(i + idx);
        out.v_mut()[i] = static_cast<std::uint8_t>(255 - i);
      }
    out.stamp(static_cast<std::int64_t>(idx) * 33'000'000, idx);
    return CameraStatus::kOk;
  }
  CameraInfo info() const override { return {40, 30, 30.0f, ChromaLayout::kI420}; }
  const char* last_error() const override { return "synthetic"; }
};

struct SynthImu final : Imu {
  const rt::Clock& clk;
  explicit SynthImu(const rt::Clock& c) : clk(c) {}
  SensorStatus latest(ImuSample& s) const override {
    const std::int64_t k = clk.now_ns() / 5'000'000;  // 200 Hz
    s = ImuSample{};
    s.q_nb[0] = std::cos(0.001f * static_cast<float>(k));
    s.q_nb[3] = std::sin(0.001f * static_cast<float>(k));
    s.rates_body_rad_s[2] = 0.01f * static_cast<float>(k % 17);
    s.t_ns = k * 5'000'000;
    s.seq = static_cast<std::uint32_t>(k);
    s.attitude_valid = true;
    return SensorStatus::kOk;
  }
};

struct SynthRange final : Rangefinder {
  const rt::Clock& clk;
  explicit SynthRange(const rt::Clock& c) : clk(c) {}
  SensorStatus latest(RangeSample& s) const override {
    const std::int64_t k = clk.now_ns() / 50'000'000;
    if (k == 0) return SensorStatus::kNoData;
    s = RangeSample{};
    s.distance_m = 10.0f + 0.1f * static_cast<float>(k);
    s.t_ns = k * 50'000'000;
    s.seq = static_cast<std::uint32_t>(k);
    s.valid = k % 7 != 0;
    return SensorStatus::kOk;
  }
};

struct SynthFcu final : FcuLink {
  const rt::Clock& clk;
  std::int64_t last_k = -1;
  explicit SynthFcu(const rt::Clock& c) : clk(c) {}
  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override {
    n = 0;
    const std::int64_t k = clk.now_ns() / 20'000'000;
    if (k == last_k) return LinkStatus::kOk;
    last_k = k;
    const std::size_t m = static_cast<std::size_t>(k % 9) + 1;
    for (; n < m && n < cap; ++n) buf[n] = static_cast<std::uint8_t>(k * 3 + static_cast<std::int64_t>(n));
    return LinkStatus::kOk;
  }
  LinkStatus write(const std::uint8_t*, std::size_t len, std::size_t& n) override {
    n = len < 6 ? len : 6;  // a slow UART: accepts at most 6 bytes per call
    return LinkStatus::kOk;
  }
};

// ---- the application under test ----
struct MiniApp {
  Camera& cam;
  const Imu& imu;
  const Rangefinder& rf;
  FcuLink& fcu;
  FlightRecorder* rec;
  StaticFrameBuffer<64, 48, true> fb;
  std::uint64_t state = 1469598103934665603ull;
  std::vector<std::uint64_t> outputs;
  int ticks = 0;

  void tick(std::int64_t t) {
    const CameraStatus cs = cam.grab(fb, 0);
    state = mix(state, &cs, sizeof cs);
    if (cs == CameraStatus::kOk) {
      const FrameView& v = fb.view();
      state = mix(state, v.y, static_cast<std::size_t>(v.width * v.height));
      state = mix(state, &v.t_ns, sizeof v.t_ns);
    }
    ImuSample s;
    if (imu.latest(s) == SensorStatus::kOk) state = mix(state, &s, sizeof s.q_nb + sizeof s.rates_body_rad_s);
    RangeSample r;
    if (rf.latest(r) == SensorStatus::kOk) state = mix(state, &r.distance_m, sizeof r.distance_m);
    std::uint8_t buf[16];
    std::size_t n = 0;
    (void)fcu.read(buf, sizeof buf, n);
    state = mix(state, buf, n);
    if (++ticks % 3 == 0) {
      std::size_t w = 0;
      std::uint8_t out[8];
      std::memcpy(out, &state, 8);
      (void)fcu.write(out, sizeof out, w);
      state = mix(state, &w, sizeof w);
    }
    outputs.push_back(state);
    if (rec) (void)rec->log_record(0x100, t, &state, sizeof state);
  }
};

constexpr std::int64_t kTick = 10'000'000;
constexpr int kTicks = 150;

alignas(64) std::uint8_t g_ring[1u << 20];

std::vector<std::uint64_t> record_live(const std::string& dir, std::uint64_t max_file_bytes) {
  rt::VirtualClock clk;
  SynthCamera cam(clk);
  SynthImu imu(clk);
  SynthRange rf(clk);
  SynthFcu fcu(clk);
  FlightRecorder rec(g_ring, sizeof g_ring);
  RecorderConfig cfg;
  cfg.dir = dir.c_str();
  cfg.frame_colour = true;
  cfg.sync_on_flush = false;
  cfg.max_file_bytes = max_file_bytes;
  cfg.max_files = 1000;
  REQUIRE(rec.open(cfg) == LogStatus::kOk);
  RecordingCamera rcam(cam, rec, clk);
  RecordingImu rimu(imu, rec, clk);
  RecordingRangefinder rrf(rf, rec, clk);
  RecordingFcuLink rfcu(fcu, rec, clk);
  MiniApp app{rcam, rimu, rrf, rfcu, &rec, {}, 1469598103934665603ull, {}, 0};
  for (int k = 0; k < kTicks; ++k) {
    clk.sleep_until_ns(k * kTick);
    app.tick(k * kTick);
    if (k % 10 == 0) rec.flush(64 * 1024);
  }
  REQUIRE(rec.close() == LogStatus::kOk);
  REQUIRE(rec.stats().records_dropped == 0);
  return app.outputs;
}

struct ReplayResult {
  std::vector<std::uint64_t> outputs;
  std::vector<std::uint8_t> written;
};

ReplayResult replay(const std::string& path, ReplayHal& hal) {
  std::string err;
  REQUIRE(hal.open(path, err));
  MiniApp app{hal.camera(), hal.imu(), hal.rangefinder(), hal.fcu(), nullptr, {}, 1469598103934665603ull, {}, 0};
  for (int k = 0; k < kTicks && !hal.at_end(); ++k) {
    hal.advance_to(k * kTick);
    app.tick(k * kTick);
  }
  return {app.outputs, hal.fcu().written()};
}

std::vector<std::uint64_t> as_states(const std::vector<RecordedOutput>& outs) {
  std::vector<std::uint64_t> v;
  for (const auto& o : outs) {
    std::uint64_t s;
    REQUIRE(o.payload.size() == 8);
    std::memcpy(&s, o.payload.data(), 8);
    v.push_back(s);
  }
  return v;
}

}  // namespace

TEST_CASE("record -> replay reproduces the live outputs bit for bit", "[replay]") {
  const std::string dir = fresh_dir("exact");
  const std::vector<std::uint64_t> live = record_live(dir, 64ull << 20);
  REQUIRE(live.size() == static_cast<std::size_t>(kTicks));
  ReplayHal hal;
  const ReplayResult a = replay(dir, hal);
  REQUIRE(hal.frames() > 40);
  REQUIRE(hal.log_stats().corrupt == 0);
  REQUIRE(hal.log_stats().torn == 0);
  REQUIRE(hal.bad_payloads() == 0);
  // the replayed app computes what the live app computed ...
  REQUIRE(a.outputs.size() == live.size());
  REQUIRE(a.outputs == live);
  // ... which is also what the log recorded as the live outputs
  REQUIRE(as_states(hal.recorded_outputs()) == live);
  // bytes to the FCU: the live link accepted only 6 of every 8 and so does the replay link
  REQUIRE(!hal.recorded_fcu_tx().empty());
  REQUIRE(a.written == hal.recorded_fcu_tx());
  // a second replay is identical
  ReplayHal hal2;
  const ReplayResult b = replay(dir, hal2);
  REQUIRE(b.outputs == a.outputs);
  REQUIRE(b.written == a.written);
}

TEST_CASE("a rotated log replays across its files", "[replay]") {
  const std::string dir = fresh_dir("rotated");
  const std::vector<std::uint64_t> live = record_live(dir, 16 * 1024);
  ReplayHal hal;
  const ReplayResult a = replay(dir, hal);
  REQUIRE(hal.sequence().files().size() > 5);
  REQUIRE(a.outputs == live);
}

TEST_CASE("a torn log replays its intact prefix", "[replay]") {
  const std::string dir = fresh_dir("torn");
  const std::vector<std::uint64_t> live = record_live(dir, 64ull << 20);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(list_log_files(dir, files, err));
  struct stat sb{};
  REQUIRE(::stat(files[0].c_str(), &sb) == 0);
  REQUIRE(::truncate(files[0].c_str(), sb.st_size * 2 / 3) == 0);
  ReplayHal hal;
  const ReplayResult a = replay(dir, hal);
  REQUIRE(hal.log_stats().torn == 1);
  const std::vector<std::uint64_t> rec = as_states(hal.recorded_outputs());
  REQUIRE(rec.size() > 20);
  REQUIRE(rec.size() < live.size());
  // every output whose inputs were all in the intact part matches the live run
  for (std::size_t i = 0; i + 1 < rec.size(); ++i) {
    REQUIRE(rec[i] == live[i]);
    REQUIRE(a.outputs[i] == live[i]);
  }
}

TEST_CASE("replay refuses what is not a log", "[replay]") {
  ReplayHal hal;
  std::string err;
  REQUIRE_FALSE(hal.open("/nonexistent/log", err));
  REQUIRE(err.find("no such file") != std::string::npos);
  const std::string dir = fresh_dir("junk");
  const std::string p = dir + "/x.klog";
  std::ofstream(p) << "definitely not a flight log";
  REQUIRE_FALSE(hal.open(p, err));
  REQUIRE(err.find("not a Kestrel flight log") != std::string::npos);
}
