// kestrel-bench control: cost of selection and control per call. Times (median / p99 over
// repetitions of a batch of calls, seeded synthetic inputs; the vehicle/target geometry is
// not simulated, only plausible varying inputs are fed):
//   follow_step     FollowController::step (accel output, following), per call
//   select_locked   TrackSelector::step, 8 good tracks, locked (1 appearance extract + blend)
//   select_reid     TrackSelector::step, 8 good tracks, lost: 8 appearance extracts + scores
//   extract_40px    AppearanceExtractor::extract of a 40 x 40 px box in a 640 x 480 BGR frame
//   extract_200px   ... of a 200 x 200 px box (bounded cost: 24 x 24 cells, <= 4 x 4 samples)
//   --json        one JSON object per stage line
//   --seed N      input seed (default 1)
//   --reps N      repetitions (default 50)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/control/follow_controller.h"
#include "algo/select/track_selector.h"
#include "app/bench/bench.h"

namespace kestrel::bench {
namespace {

using namespace kestrel::algo;
using SteadyClock = std::chrono::steady_clock;

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

void report(bool json, const char* stage, const std::vector<double>& ns) {
  if (json)
    std::printf("{\"bench\":\"control\",\"stage\":\"%s\",\"n\":%zu,\"median_ns\":%.1f,\"p99_ns\":%.1f,\"per\":\"call\"}\n",
                stage, ns.size(), quantile(ns, 0.5), quantile(ns, 0.99));
  else
    std::printf("%-14s median %9.1f ns  p99 %9.1f ns  per call\n", stage, quantile(ns, 0.5), quantile(ns, 0.99));
}

template <typename F>
std::vector<double> time_batches(int reps, int batch, F&& f) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(reps));
  for (int r = 0; r < reps; ++r) {
    const auto t0 = SteadyClock::now();
    for (int i = 0; i < batch; ++i) f(i);
    const auto t1 = SteadyClock::now();
    out.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
  }
  return out;
}

TrackReport blob_track(std::uint32_t id, float u, float v, float r, float f, float cx, float cy) {
  TrackReport t;
  t.id = id;
  t.good = true;
  t.pos = Eigen::Vector2f((u - cx) / f, (v - cy) / f);
  t.box = Box{t.pos.x() - r / f, t.pos.y() - r / f, t.pos.x() + r / f, t.pos.y() + r / f};
  return t;
}

int run(int argc, char** argv) {
  const bench::CommonArgs args = bench::parse_common(argc, argv);
  const bool json = args.json;
  const int reps = args.reps;
  const std::uint32_t seed = args.seed;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);

  // --- follow_step ---
  {
    FollowController c;
    if (c.init(FollowParams{}) != ControlStatus::kOk) return 1;
    constexpr int kN = 2000;
    std::vector<TrackReport> tr(kN);
    std::vector<Attitude> att(kN);
    std::vector<HeightSample> hs(kN);
    for (int i = 0; i < kN; ++i) {
      tr[static_cast<std::size_t>(i)].id = 1;
      tr[static_cast<std::size_t>(i)].good = true;
      tr[static_cast<std::size_t>(i)].pos = Eigen::Vector2f(0.1f * u(rng), 0.1f * u(rng));
      tr[static_cast<std::size_t>(i)].vel = Eigen::Vector2f(0.05f * u(rng), 0.05f * u(rng));
      att[static_cast<std::size_t>(i)].q_nb =
          Eigen::Quaternionf(Eigen::AngleAxisf(0.1f * u(rng), Eigen::Vector3f(u(rng), u(rng), 1.0f).normalized()));
      att[static_cast<std::size_t>(i)].rates_body = Eigen::Vector3f(0.1f * u(rng), 0.1f * u(rng), 0.1f * u(rng));
      att[static_cast<std::size_t>(i)].valid = true;
      hs[static_cast<std::size_t>(i)] = HeightSample{10.0f + 0.1f * u(rng), 0, true};
    }
    std::int64_t t = 1'000'000'000;
    c.engage(t);
    int follows = 0;
    const auto ns = time_batches(reps, kN, [&](int i) {
      t += 33'333'333;
      const std::size_t k = static_cast<std::size_t>(i);
      att[k].t_ns = t;
      hs[k].t_ns = t;
      const Setpoint& s = c.step({&tr[k], t}, att[k], hs[k], nullptr, t);
      follows += s.mode == SetpointMode::kAccel;
    });
    report(json, "follow_step", ns);
    if (follows == 0) std::fprintf(stderr, "bench control: controller never followed\n");
  }

  // --- selection ---
  constexpr int kW = 640, kH = 480;
  constexpr float kF = 500.0f, kCx = 320.0f, kCy = 240.0f;
  cv::Mat frame(kH, kW, CV_8UC3);
  cv::randu(frame, cv::Scalar(60, 60, 60), cv::Scalar(180, 180, 180));
  TrackList tl;
  for (std::uint32_t k = 0; k < 8; ++k) {
    const float uu = 60.0f + 70.0f * static_cast<float>(k), vv = 240.0f + 100.0f * u(rng);
    cv::circle(frame, cv::Point(static_cast<int>(uu), static_cast<int>(vv)), 18,
               cv::Scalar(40 + 25 * k, 200 - 20 * k, 90 + 15 * k), cv::FILLED);
    tl.tracks.push_back(blob_track(k + 1, uu, vv, 20.0f, kF, kCx, kCy));
  }
  SelectParams sp;
  sp.appearance.fx = sp.appearance.fy = kF;
  sp.appearance.cx = kCx;
  sp.appearance.cy = kCy;
  {
    TrackSelector sel;
    if (sel.init(sp) != SelectStatus::kOk) return 1;
    std::int64_t t = 0;
    const auto ns = time_batches(reps, 500, [&](int) { sel.step(tl, &frame, {}, t += 33'333'333); });
    report(json, "select_locked", ns);
  }
  {
    TrackSelector sel;
    if (sel.init(sp) != SelectStatus::kOk) return 1;
    SelectCommand cmd;
    cmd.kind = SelectCommand::Kind::kSelectId;
    cmd.id = 99;
    TrackList one;
    one.tracks.push_back(blob_track(99, 320, 240, 20.0f, kF, kCx, kCy));
    std::int64_t t = 0;
    sel.step(one, &frame, cmd, t += 33'333'333);
    for (int i = 0; i < 10; ++i) sel.step(one, &frame, {}, t += 33'333'333);
    sel.step(tl, &frame, {}, t += 33'333'333);  // 99 gone: lost; profile of a grey patch matches nothing
    const auto ns = time_batches(reps, 200, [&](int) { sel.step(tl, &frame, {}, t += 1'000'000); });
    report(json, "select_reid", ns);
    if (sel.selection().state != SelectState::kLost) std::fprintf(stderr, "bench control: select_reid not lost\n");
  }
  {
    AppearanceExtractor ex;
    if (ex.init(sp.appearance) != AppearanceStatus::kOk) return 1;
    Histogram h;
    const TrackReport small = blob_track(1, 320, 240, 20.0f, kF, kCx, kCy);
    const TrackReport big = blob_track(1, 320, 240, 100.0f, kF, kCx, kCy);
    report(json, "extract_40px", time_batches(reps, 1000, [&](int) { ex.extract(frame, small.box, h); }));
    report(json, "extract_200px", time_batches(reps, 1000, [&](int) { ex.extract(frame, big.box, h); }));
  }
  return 0;
}

}  // namespace
KESTREL_BENCH(control, "selection (policies, appearance, re-id) and follow controller per call", run);
}  // namespace kestrel::bench
