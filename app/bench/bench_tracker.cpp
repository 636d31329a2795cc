// kestrel-bench tracker: R-RANSAC tracker (algo/mtt) per-scan cost vs the number of targets
// (1..M tracks in the bank) and clutter points per scan. Synthetic 30 Hz scans in normalized
// coordinates: T constant-velocity targets bouncing inside the field of view (P_D 0.9, noise
// sigma 0.005) plus C uniform clutter points, a camera translating slowly (a valid H every
// scan, so the Theorem 1 transform of the window and the bank runs every scan). The tracker
// runs `--warmup` scans (tracks born, window full) before `--scans` timed steps; scans are
// generated before timing.
//   --json          one JSON object per (tracks, clutter) row, then a totals line
//   --seed N        scene seed (default 1)
//   --scans N       timed scans per row (default 300), --warmup N (default 60)
//   --tracks LIST   comma-separated target counts (default 1,2,5,10,16)
//   --clutter LIST  comma-separated clutter counts (default 0,10,25,50,100,200)
//   --quick         only the 10 tracks + 50 clutter row (for callgrind)
// A scan holds at most kMaxScanMeasurements (64) measurements (algo/types): rows whose
// targets + clutter exceed it are run with the clutter capped and marked "capped".
// Target (issue 4): <= 100 us median per scan at 10 tracks + 50 clutter; linear in clutter.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "algo/mtt/tracker.h"
#include "app/bench/bench.h"

namespace kestrel::bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace mtt = kestrel::algo::mtt;

struct Row {
  int targets = 0, clutter = 0, clutter_used = 0;
  double median_us = 0, p99_us = 0, mean_us = 0, max_us = 0;
  double bank = 0, good = 0;  // mean tracks in the bank / good tracks reported
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> v;
  const char* p = s;
  while (*p) {
    char* e = nullptr;
    const long x = std::strtol(p, &e, 10);
    if (e == p) break;
    v.push_back(static_cast<int>(x));
    p = *e == ',' ? e + 1 : e;
  }
  return v;
}

Row run_row(int targets, int clutter, int warmup, int scans, std::uint32_t seed) {
  Row r;
  r.targets = targets;
  r.clutter = clutter;
  const int cap = static_cast<int>(mtt::kMaxScanMeasurements);
  r.clutter_used = std::max(0, std::min(clutter, cap - targets));
  mtt::TrackerParams p;
  p.max_tracks = std::max<std::size_t>(static_cast<std::size_t>(targets), 10);
  if (p.max_tracks > mtt::kMaxBank) p.max_tracks = mtt::kMaxBank;
  const Eigen::Vector2d lo(-0.6, -0.45), hi(0.6, 0.45);
  p.fov_min = lo.cast<float>();
  p.fov_max = hi.cast<float>();
  auto tracker = std::make_unique<mtt::Tracker>(p);

  std::mt19937 rng(seed * 7919u + static_cast<std::uint32_t>(targets * 131 + clutter));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.005);
  std::vector<Eigen::Vector2d> pos(static_cast<std::size_t>(targets)), vel(static_cast<std::size_t>(targets));
  for (int i = 0; i < targets; ++i) {
    pos[static_cast<std::size_t>(i)] = {lo.x() + 0.1 + u01(rng) * (hi.x() - lo.x() - 0.2),
                                        lo.y() + 0.1 + u01(rng) * (hi.y() - lo.y() - 0.2)};
    const double a = u01(rng) * 6.283185307179586, s = 0.03 + 0.08 * u01(rng);
    vel[static_cast<std::size_t>(i)] = {s * std::cos(a), s * std::sin(a)};
  }
  const int total = warmup + scans;
  const double dt = 1.0 / 30.0;
  const std::int64_t dt_ns = 33'333'333;
  std::vector<algo::MeasurementScan> sc(static_cast<std::size_t>(total));
  std::vector<algo::FrameMotion> mo(static_cast<std::size_t>(total));
  const Eigen::Vector2d cam_step(0.0015, 0.0005);  // camera translation per scan (normalized)
  for (int k = 0; k < total; ++k) {
    auto& s = sc[static_cast<std::size_t>(k)];
    s.t_ns = 1'000'000'000LL + k * dt_ns;
    for (int i = 0; i < targets; ++i) {
      auto& q = pos[static_cast<std::size_t>(i)];
      auto& v = vel[static_cast<std::size_t>(i)];
      q += (v - cam_step / dt) * dt;  // image motion = target motion - camera motion
      for (int d = 0; d < 2; ++d)
        if (q[d] < lo[d] + 0.05 || q[d] > hi[d] - 0.05) {
          v[d] = -v[d];
          q[d] = std::clamp(q[d], lo[d] + 0.05, hi[d] - 0.05);
        }
      if (u01(rng) >= 0.9) continue;
      algo::Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(q.x() + noise(rng)), static_cast<float>(q.y() + noise(rng)));
      m.cov = Eigen::Matrix2f::Identity() * 2.5e-5f;
      m.box = algo::Box{m.pos.x() - 0.02f, m.pos.y() - 0.02f, m.pos.x() + 0.02f, m.pos.y() + 0.02f};
      (void)s.z.push_back(m);
    }
    for (int c = 0; c < r.clutter_used; ++c) {
      algo::Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(lo.x() + u01(rng) * (hi.x() - lo.x())),
                              static_cast<float>(lo.y() + u01(rng) * (hi.y() - lo.y())));
      m.cov = Eigen::Matrix2f::Identity() * 2.5e-5f;
      m.box = algo::Box{m.pos.x() - 0.02f, m.pos.y() - 0.02f, m.pos.x() + 0.02f, m.pos.y() + 0.02f};
      if (s.z.push_back(m) != rt::Status::kOk) break;
    }
    for (std::size_t i = s.z.size(); i > 1; --i) std::swap(s.z[i - 1], s.z[rng() % i]);
    auto& f = mo[static_cast<std::size_t>(k)];
    f.t_ns = s.t_ns;
    f.dt_ns = dt_ns;
    f.valid = k > 0;
    f.H = Eigen::Matrix3d::Identity();
    f.H(0, 2) = -cam_step.x();
    f.H(1, 2) = -cam_step.y();
  }
  algo::TrackList out;
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(scans));
  double bank = 0, good = 0;
  for (int k = 0; k < total; ++k) {
    const auto t0 = Clock::now();
    (void)tracker->step(sc[static_cast<std::size_t>(k)], mo[static_cast<std::size_t>(k)], out);
    const double d = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    if (k < warmup) continue;
    us.push_back(d);
    bank += static_cast<double>(tracker->num_tracks());
    for (const auto& t : out.tracks) good += t.good ? 1 : 0;
  }
  r.median_us = quantile(us, 0.5);
  r.p99_us = quantile(us, 0.99);
  r.max_us = quantile(us, 1.0);
  double sum = 0;
  for (double x : us) sum += x;
  r.mean_us = us.empty() ? 0 : sum / static_cast<double>(us.size());
  r.bank = bank / std::max(1, scans);
  r.good = good / std::max(1, scans);
  return r;
}

void print_row(bool json, const Row& r) {
  const bool capped = r.clutter_used != r.clutter;
  if (json)
    std::printf("{\"bench\":\"tracker\",\"tracks\":%d,\"clutter\":%d,\"clutter_used\":%d,\"capped\":%s,"
                "\"median_us\":%.2f,\"p99_us\":%.2f,\"mean_us\":%.2f,\"max_us\":%.2f,\"bank_mean\":%.2f,"
                "\"good_mean\":%.2f}\n",
                r.targets, r.clutter, r.clutter_used, capped ? "true" : "false", r.median_us, r.p99_us, r.mean_us,
                r.max_us, r.bank, r.good);
  else
    std::printf("%6d %8d %8d%s %10.1f %10.1f %10.1f %10.1f %7.1f %7.1f\n", r.targets, r.clutter, r.clutter_used,
                capped ? "*" : " ", r.median_us, r.p99_us, r.mean_us, r.max_us, r.bank, r.good);
}

// Least squares cost = a + b*c (+ q*c^2): slope per clutter point and the quadratic share.
void fit(const std::vector<Row>& rows, double& a, double& b, double& q, double& quad_share) {
  a = b = q = quad_share = 0;
  if (rows.size() < 3) return;
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows.size()), 3);
  Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double c = rows[i].clutter_used;
    A.row(static_cast<Eigen::Index>(i)) << 1.0, c, c * c;
    y[static_cast<Eigen::Index>(i)] = rows[i].median_us;
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(y);
  Eigen::MatrixXd A1 = A.leftCols(2);
  const Eigen::Vector2d l = A1.colPivHouseholderQr().solve(y);
  a = l[0];
  b = l[1];
  q = x[2];
  const double cmax = rows.back().clutter_used;
  const double lin_at_max = std::abs(x[1] * cmax) + std::abs(x[2] * cmax * cmax);
  quad_share = lin_at_max > 0 ? std::abs(x[2] * cmax * cmax) / lin_at_max : 0;
}

int run(int argc, char** argv) {
  bool json = false, quick = false;
  int scans = 300, warmup = 60;
  std::uint32_t seed = 1;
  std::vector<int> tracks{1, 2, 5, 10, 16}, clutter{0, 10, 25, 50, 100, 200};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--scans") && i + 1 < argc) scans = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--warmup") && i + 1 < argc) warmup = std::max(0, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = static_cast<std::uint32_t>(std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--tracks") && i + 1 < argc) tracks = parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--clutter") && i + 1 < argc) clutter = parse_list(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: kestrel-bench tracker [--json] [--seed N] [--scans N] [--warmup N] [--tracks 1,2,..] "
                   "[--clutter 0,10,..] [--quick]\n");
      return 2;
    }
  }
  if (quick) {
    tracks = {10};
    clutter = {50};
  }
  for (int t : tracks)
    if (t < 1 || t > static_cast<int>(mtt::kMaxBank)) {
      std::fprintf(stderr, "kestrel-bench tracker: --tracks values must be 1..%zu (kMaxBank)\n", mtt::kMaxBank);
      return 2;
    }
  if (!json)
    std::printf("kestrel-bench tracker: %d timed scans per row after %d warm-up scans, 30 Hz, window %zu, "
                "scan capacity %zu (* = clutter capped)\n%6s %8s %9s %10s %10s %10s %10s %7s %7s\n",
                scans, warmup, mtt::TrackerParams{}.window_scans, mtt::kMaxScanMeasurements, "tracks", "clutter",
                "used", "median_us", "p99_us", "mean_us", "max_us", "bank", "good");
  std::vector<Row> at10;
  Row target{};
  bool have_target = false;
  for (int t : tracks)
    for (int c : clutter) {
      const Row r = run_row(t, c, warmup, scans, seed);
      print_row(json, r);
      if (t == 10 && (at10.empty() || r.clutter_used != at10.back().clutter_used)) at10.push_back(r);
      if (t == 10 && c == 50) {
        target = r;
        have_target = true;
      }
    }
  double a = 0, b = 0, q = 0, share = 0;
  fit(at10, a, b, q, share);
  const bool met = have_target && target.median_us <= 100.0;
  if (json)
    std::printf("{\"bench\":\"tracker\",\"stage\":\"totals\",\"target_10x50_median_us\":%.2f,\"target_met\":%s,"
                "\"fit_tracks\":10,\"intercept_us\":%.2f,\"us_per_clutter\":%.3f,\"quad_coeff\":%.5f,"
                "\"quad_share_at_max\":%.3f}\n",
                target.median_us, have_target ? (met ? "true" : "false") : "null", a, b, q, share);
  else {
    if (have_target)
      std::printf("10 tracks + 50 clutter: median %.1f us, p99 %.1f us (target <= 100 us: %s)\n", target.median_us,
                  target.p99_us, met ? "met" : "NOT met");
    if (at10.size() >= 3)
      std::printf("cost vs clutter at 10 tracks: %.1f us + %.3f us per clutter point; quadratic term %.5f us/pt^2 "
                  "(%.0f %% of the cost at %d points)\n",
                  a, b, q, 100 * share, at10.back().clutter_used);
  }
  return 0;
}

}  // namespace

KESTREL_BENCH(tracker, "R-RANSAC tracker: per-scan cost vs tracks (1..M) and clutter", run);

}  // namespace kestrel::bench
