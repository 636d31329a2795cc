// Degenerate inputs and invariants of the R-RANSAC tracker (issue 4): frames without a usable
// homography (tracks coast with inflated covariance, keep their IDs), NaN/inf/non-PD
// measurements (dropped, with a status), scans at capacity, time going backwards, a full bank,
// zero heap allocations over 1000 scans with the allocation guard armed, determinism (same seed
// + same inputs -> identical track lists) and IDs never reused.
// The scene generator below is allocation-free (fixed arrays, std::mt19937) so that it can run
// inside the armed guard; no Catch2 macro is used while a guard is armed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/LU>

#include "algo/mtt/kalman.h"
#include "algo/mtt/tracker.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using namespace kestrel::algo::mtt;

namespace {

constexpr double kRate = 30.0;
constexpr std::int64_t kDtNs = 33'333'333;

Eigen::Vector2d apply_h(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.head<2>() / q.z();
}

// Up to 8 constant-velocity targets in a reference ground frame, seen by a camera whose frame k
// is W(k) (slow rotation + translation + slight perspective when `moving`). Targets bounce off
// the FOV borders (in the reference frame) so they stay in view; `life` limits each one's time.
struct Scene {
  int n_targets = 3;
  int clutter = 10;
  double pd = 0.9;
  double sigma = 0.005;
  bool moving = false;
  std::uint32_t seed = 1;
  // Target i exists for t in [t0[i], t1[i]].
  std::array<Eigen::Vector2d, 8> p0{}, v{};
  std::array<double, 8> t0{}, t1{};
  std::mt19937 rng;

  explicit Scene(int n, int clut, std::uint32_t s, bool mov) : n_targets(n), clutter(clut), moving(mov), seed(s), rng(s) {
    std::mt19937 g(s * 31u + 7u);
    std::uniform_real_distribution<double> pos(-0.4, 0.4), ang(0, 2 * M_PI), spd(0.02, 0.08);
    for (int i = 0; i < 8; ++i) {
      const double a = ang(g), sp = spd(g);
      p0[static_cast<std::size_t>(i)] = {pos(g), 0.7 * pos(g)};
      v[static_cast<std::size_t>(i)] = {sp * std::cos(a), sp * std::sin(a)};
      t0[static_cast<std::size_t>(i)] = 0;
      t1[static_cast<std::size_t>(i)] = 1e9;
    }
  }

  Eigen::Matrix3d W(int k) const {
    if (!moving) return Eigen::Matrix3d::Identity();
    const double a = 0.001 * k * std::sin(0.01 * k);
    Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
    H(0, 0) = H(1, 1) = std::cos(a);
    H(0, 1) = -std::sin(a);
    H(1, 0) = std::sin(a);
    H(0, 2) = 0.05 * std::sin(0.013 * k);
    H(1, 2) = 0.04 * std::cos(0.017 * k) - 0.04;
    H(2, 0) = 0.02 * std::sin(0.011 * k);
    H(2, 1) = 0.02 * std::sin(0.007 * k);
    return H;
  }

  // Target position in the reference frame at t (bouncing in a box inside the FOV).
  bool truth_ref(int i, double t, Eigen::Vector2d& p) const {
    const auto u = static_cast<std::size_t>(i);
    if (t < t0[u] || t > t1[u]) return false;
    auto bounce = [](double x, double lim) {
      const double period = 4 * lim;
      double y = std::fmod(x + lim, period);
      if (y < 0) y += period;
      return y < 2 * lim ? y - lim : 3 * lim - y;
    };
    const Eigen::Vector2d q = p0[u] + v[u] * (t - t0[u]);
    p = {bounce(q.x(), 0.5), bounce(q.y(), 0.35)};
    return true;
  }

  void make(int k, MeasurementScan& scan, FrameMotion& motion) {
    std::normal_distribution<double> noise(0.0, sigma);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const double t = k / kRate;
    scan.t_ns = 1'000'000'000LL + k * kDtNs;
    scan.z.clear();
    const Eigen::Matrix3d Wk = W(k);
    for (int i = 0; i < n_targets; ++i) {
      Eigen::Vector2d p;
      if (!truth_ref(i, t, p)) continue;
      p = apply_h(Wk, p);
      if (u01(rng) >= pd) continue;
      Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(p.x() + noise(rng)), static_cast<float>(p.y() + noise(rng)));
      m.cov = Eigen::Matrix2f::Identity() * static_cast<float>(sigma * sigma);
      m.box = Box{m.pos.x() - 0.02f, m.pos.y() - 0.02f, m.pos.x() + 0.02f, m.pos.y() + 0.02f};
      (void)scan.z.push_back(m);
    }
    for (int c = 0; c < clutter; ++c) {
      Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(-0.9 + 1.8 * u01(rng)), static_cast<float>(-0.7 + 1.4 * u01(rng)));
      m.cov = Eigen::Matrix2f::Identity() * static_cast<float>(sigma * sigma);
      if (scan.z.push_back(m) != kestrel::rt::Status::kOk) break;
    }
    for (std::size_t i = scan.z.size(); i > 1; --i) std::swap(scan.z[i - 1], scan.z[rng() % i]);
    motion.t_ns = scan.t_ns;
    motion.dt_ns = kDtNs;
    motion.valid = k > 0;
    motion.H = Wk * W(k - 1).inverse();
    motion.H /= motion.H(2, 2);
  }
};

std::unique_ptr<Tracker> make_tracker(const TrackerParams& p = TrackerParams{}) { return std::make_unique<Tracker>(p); }

std::vector<std::uint32_t> good_ids(const TrackList& out) {
  std::vector<std::uint32_t> ids;
  for (const auto& t : out.tracks)
    if (t.good) ids.push_back(t.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

bool all_finite(const TrackList& out) {
  for (const auto& t : out.tracks)
    if (!t.pos.allFinite() || !t.vel.allFinite() || !t.cov.allFinite()) return false;
  return true;
}

}  // namespace

TEST_CASE("no valid homography: tracks coast with inflated covariance and keep their IDs", "[mtt][degenerate]") {
  Scene sc(3, 5, 11, true);
  sc.pd = 1.0;
  auto tr = make_tracker();
  MeasurementScan scan;
  FrameMotion motion;
  TrackList out;
  int k = 0;
  for (; k < 60; ++k) {
    sc.make(k, scan, motion);
    (void)tr->step(scan, motion, out);
  }
  const std::vector<std::uint32_t> ids_before = good_ids(out);
  REQUIRE(ids_before.size() == 3);

  // Reference: the same tracker state, one scan without measurements with a valid H versus an
  // invalid one. The coasted copy must have exactly the predicted state and a larger covariance.
  auto ref = std::make_unique<Tracker>(*tr);
  auto coast = std::make_unique<Tracker>(*tr);
  sc.make(k, scan, motion);
  scan.z.clear();
  FrameMotion identity = motion;
  identity.H.setIdentity();
  FrameMotion invalid = motion;
  invalid.valid = false;
  TrackList out_ref, out_coast;
  CHECK(ref->step(scan, identity, out_ref) == Status::kOk);
  CHECK(coast->step(scan, invalid, out_coast) == Status::kNoMotion);
  CHECK(coast->stats().no_motion_frames == tr->stats().no_motion_frames + 1);
  REQUIRE(ref->num_tracks() == coast->num_tracks());
  for (std::size_t i = 0; i < ref->num_tracks(); ++i) {
    const Track& a = ref->track(i);
    const Track& b = coast->track(i);
    CHECK(a.id == b.id);
    CHECK((a.x - b.x).norm() < 1e-12);  // same prediction (identity motion vs none)
    const Mat6 dP = b.P - a.P;
    // Inflation before the prediction: F diag(pv, pv, vv, vv) F' added.
    const double dt = static_cast<double>(kDtNs) * 1e-9;
    const TrackerParams d{};
    CHECK(dP(0, 0) == Approx(d.no_motion_pos_var + dt * dt * d.no_motion_vel_var).epsilon(1e-6));
    CHECK(dP(2, 2) == Approx(d.no_motion_vel_var).epsilon(1e-6));
    CHECK(dP(0, 2) == Approx(dt * d.no_motion_vel_var).epsilon(1e-6));
    CHECK(b.P.allFinite());
  }

  // Now in the real run: several invalid frames in a row (valid=false, NaN H, singular H, H with
  // h33 = 0) with measurements, then normal frames: same IDs, everything finite.
  Eigen::Matrix3d bad[4];
  bad[0] = Eigen::Matrix3d::Identity();
  bad[1] = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bad[2] = Eigen::Matrix3d::Zero();
  bad[3] = Eigen::Matrix3d::Identity();
  bad[3](2, 2) = 0.0;
  for (int j = 0; j < 4; ++j, ++k) {
    sc.make(k, scan, motion);
    motion.H = bad[j];
    motion.valid = j != 0;  // bad[0]: flagged invalid; the others claim validity but are unusable
    CHECK(tr->step(scan, motion, out) == Status::kNoMotion);
    CHECK(all_finite(out));
  }
  // A real camera motion happened during those frames (the truth kept moving with W), so the
  // tracks must re-acquire with their inflated covariance.
  for (int j = 0; j < 30; ++j, ++k) {
    sc.make(k, scan, motion);
    (void)tr->step(scan, motion, out);
    REQUIRE(all_finite(out));
  }
  // Every track kept its ID. (With the partial-measurement variance, tracker.partial_var_scale,
  // one more track is born during the re-acquisition in this scene: listed in the README's
  // known gaps.)
  const std::vector<std::uint32_t> ids_after = good_ids(out);
  for (const std::uint32_t id : ids_before) CHECK(std::find(ids_after.begin(), ids_after.end(), id) != ids_after.end());
  CHECK(ids_after.size() <= ids_before.size() + 1);
  CHECK(tr->stats().no_motion_frames == 4);
}

TEST_CASE("NaN/inf/non-PD measurements are dropped with a status", "[mtt][degenerate]") {
  Scene sc(2, 5, 12, false);
  auto tr = make_tracker();
  MeasurementScan scan;
  FrameMotion motion;
  TrackList out;
  for (int k = 0; k < 40; ++k) {
    sc.make(k, scan, motion);
    (void)tr->step(scan, motion, out);
  }
  const std::vector<std::uint32_t> ids = good_ids(out);
  REQUIRE(ids.size() == 2);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (int k = 40; k < 80; ++k) {
    sc.make(k, scan, motion);
    Measurement m;
    m.pos = {nan, 0.1f};
    REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    m.pos = {0.1f, inf};
    REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    m.pos = {0.1f, 0.1f};
    m.cov << inf, 0, 0, 1e-4f;
    REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    m.cov << -1e-3f, 0, 0, 1e-4f;  // not positive definite
    REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    m.cov << 1e-4f, 2e-4f, 2e-4f, 1e-4f;  // det < 0
    REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    const auto before = tr->stats().rejected_measurements;
    CHECK(tr->step(scan, motion, out) == Status::kRejectedMeasurements);
    CHECK(tr->stats().rejected_measurements == before + 5);
    REQUIRE(all_finite(out));
  }
  CHECK(good_ids(out) == ids);
  // Nothing rejected when the scan is clean.
  sc.make(80, scan, motion);
  CHECK(tr->step(scan, motion, out) == Status::kOk);
}

TEST_CASE("scan at capacity, time going backwards, bank full, clamped params: statuses, no UB", "[mtt][degenerate]") {
  SECTION("a scan cannot exceed capacity; a full scan of clutter is processed") {
    MeasurementScan scan;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-0.7, 0.7);
    Measurement m;
    m.cov = Eigen::Matrix2f::Identity() * 2.5e-5f;
    for (std::size_t i = 0; i < kMaxScanMeasurements; ++i) {
      m.pos = {static_cast<float>(u(rng)), static_cast<float>(u(rng))};
      REQUIRE(scan.z.push_back(m) == kestrel::rt::Status::kOk);
    }
    CHECK(scan.z.push_back(m) == kestrel::rt::Status::kFull);  // overflow: a status, unchanged
    CHECK(scan.z.size() == kMaxScanMeasurements);
    auto tr = make_tracker();
    TrackList out;
    FrameMotion motion;
    for (int k = 0; k < 100; ++k) {
      scan.t_ns = 1'000'000'000LL + k * kDtNs;
      for (auto& z : scan.z) z.pos = {static_cast<float>(u(rng)), static_cast<float>(u(rng))};
      motion.valid = k > 0;
      const Status s = tr->step(scan, motion, out);
      REQUIRE((s == Status::kOk || s == Status::kBankFull));
      REQUIRE(all_finite(out));
      REQUIRE(tr->num_tracks() <= tr->params().max_tracks);
      REQUIRE(tr->window().scan(0).n == kMaxScanMeasurements);
    }
    CHECK(good_ids(out).empty());  // 64 clutter points per scan, no target
  }
  SECTION("time not increasing: scan ignored, state unchanged") {
    Scene sc(2, 3, 13, false);
    auto tr = make_tracker();
    MeasurementScan scan;
    FrameMotion motion;
    TrackList out, out2;
    for (int k = 0; k < 30; ++k) {
      sc.make(k, scan, motion);
      (void)tr->step(scan, motion, out);
    }
    const auto snapshot = std::make_unique<Tracker>(*tr);
    scan.t_ns -= kDtNs;  // older than the last scan
    CHECK(tr->step(scan, motion, out2) == Status::kTimeNotIncreasing);
    CHECK(tr->stats().time_not_increasing == 1);
    CHECK(tr->stats().scans == snapshot->stats().scans);
    REQUIRE(tr->num_tracks() == snapshot->num_tracks());
    for (std::size_t i = 0; i < tr->num_tracks(); ++i) {
      CHECK(tr->track(i).x == snapshot->track(i).x);
      CHECK(tr->track(i).P == snapshot->track(i).P);
    }
    CHECK(out2.tracks.size() == out.tracks.size());
    scan.t_ns += kDtNs;  // equal to the last scan
    CHECK(tr->step(scan, motion, out2) == Status::kTimeNotIncreasing);
  }
  SECTION("more targets than the bank: kBankFull, never more than M tracks") {
    TrackerParams p;
    p.max_tracks = 3;
    Scene sc(8, 0, 14, false);
    sc.pd = 1.0;
    auto tr = make_tracker(p);
    MeasurementScan scan;
    FrameMotion motion;
    TrackList out;
    bool full = false;
    for (int k = 0; k < 120; ++k) {
      sc.make(k, scan, motion);
      const Status s = tr->step(scan, motion, out);
      full |= s == Status::kBankFull;
      REQUIRE(tr->num_tracks() <= 3);
      REQUIRE(out.tracks.size() <= 3);
    }
    CHECK(full);
    CHECK(tr->stats().births_refused + tr->stats().tracks_pruned > 0);
    CHECK(good_ids(out).size() == 3);
  }
  SECTION("out-of-range params are clamped with kInvalidParams") {
    TrackerParams p;
    p.window_scans = 1000;
    p.max_tracks = 1000;
    p.max_init_per_scan = 99;
    p.gate = std::nan("");
    p.process_noise = -1.0;
    auto tr = make_tracker(p);
    CHECK(tr->config_status() == Status::kInvalidParams);
    CHECK(tr->params().window_scans == kMaxWindowScans);
    CHECK(tr->params().max_tracks == kMaxBank);
    CHECK(tr->params().max_init_per_scan == kMaxInitPerScan);
    CHECK(std::isfinite(tr->params().gate));
    CHECK(tr->params().process_noise > 0);
    CHECK(make_tracker()->config_status() == Status::kOk);
  }
  SECTION("a NaN or negative birth velocity variance alone is refused (the default is used)") {
    for (const double v : {std::nan(""), -1e-3}) {
      TrackerParams p;
      p.birth_meas_vel_var = v;
      auto tr = make_tracker(p);
      CHECK(tr->config_status() == Status::kInvalidParams);
      CHECK(tr->params().birth_meas_vel_var == TrackerParams{}.birth_meas_vel_var);
    }
  }
}

TEST_CASE("1000 scans with the allocation guard armed: zero allocations", "[mtt][degenerate][alloc]") {
  REQUIRE(kestrel::test::alloc_guard_active());
  // Moving camera, 5 targets, clutter, an invalid frame every 97 scans, a NaN every 50.
  TrackerParams p;
  const char* name = "GNN CV";
  auto sc = std::make_unique<Scene>(5, 20, 21, true);
  auto tr = make_tracker(p);
  auto scan = std::make_unique<MeasurementScan>();
  auto out = std::make_unique<TrackList>();
  FrameMotion motion;
  std::size_t max_tracks = 0, statuses_bad = 0;
  std::uint64_t n_alloc = 0;
  {
    kestrel::test::AllocGuard g;
    for (int k = 0; k < 1000; ++k) {
      sc->make(k, *scan, motion);
      if (k % 97 == 96) motion.valid = false;
      if (k % 50 == 49) {
        Measurement m;
        m.pos = {std::numeric_limits<float>::quiet_NaN(), 0.f};
        (void)scan->z.push_back(m);
      }
      const Status s = tr->step(*scan, motion, *out);
      if (s == Status::kTimeNotIncreasing) ++statuses_bad;
      max_tracks = std::max(max_tracks, tr->num_tracks());
    }
    n_alloc = g.count();
    g.disarm();
  }
  std::printf("alloc guard (%s): %llu allocations over 1000 scans; ids issued %llu, max bank %zu, no-motion %llu\n",
              name, static_cast<unsigned long long>(n_alloc), static_cast<unsigned long long>(tr->stats().ids_issued), max_tracks,
              static_cast<unsigned long long>(tr->stats().no_motion_frames));
  REQUIRE(n_alloc == 0);
  // The loop really exercised the tracker.
  CHECK(statuses_bad == 0);
  CHECK(tr->stats().ids_issued >= 5);
  CHECK(tr->stats().no_motion_frames == 10);
  CHECK(tr->stats().rejected_measurements == 20);
  CHECK(tr->stats().ransac_hypotheses > 0);
}

TEST_CASE("same seed + same inputs give identical track lists; IDs are never reused", "[mtt][degenerate]") {
  // Targets that appear and disappear so that tracks die and new IDs are issued.
  auto run = [](std::vector<TrackList>& lists) {
    auto sc = std::make_unique<Scene>(6, 15, 31, true);
    for (int i = 0; i < 6; ++i) {
      sc->t0[static_cast<std::size_t>(i)] = 2.0 * i;
      sc->t1[static_cast<std::size_t>(i)] = 2.0 * i + 5.0;
    }
    auto tr = make_tracker();
    MeasurementScan scan;
    FrameMotion motion;
    TrackList out;
    for (int k = 0; k < 600; ++k) {
      sc->make(k, scan, motion);
      (void)tr->step(scan, motion, out);
      lists.push_back(out);
    }
    return tr->stats().ids_issued;
  };
  std::vector<TrackList> a, b;
  const auto ids_a = run(a);
  const auto ids_b = run(b);
  CHECK(ids_a == ids_b);
  REQUIRE(a.size() == b.size());
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].tracks.size() != b[k].tracks.size()) { ++mismatches; continue; }
    for (std::size_t i = 0; i < a[k].tracks.size(); ++i) {
      const TrackReport& x = a[k].tracks[i];
      const TrackReport& y = b[k].tracks[i];
      if (x.id != y.id || x.good != y.good || std::memcmp(x.pos.data(), y.pos.data(), sizeof(float) * 2) != 0 ||
          std::memcmp(x.vel.data(), y.vel.data(), sizeof(float) * 2) != 0 ||
          std::memcmp(x.cov.data(), y.cov.data(), sizeof(float) * 16) != 0)
        ++mismatches;
    }
  }
  CHECK(mismatches == 0);

  // IDs never reused: once an ID leaves the reported list it never comes back, and every new ID
  // is larger than all earlier ones.
  std::set<std::uint32_t> alive, dead;
  std::uint32_t max_id = 0;
  std::size_t reused = 0, not_increasing = 0, dup = 0;
  for (const TrackList& l : a) {
    std::set<std::uint32_t> now;
    for (const auto& t : l.tracks) {
      if (t.id == 0) continue;
      if (!now.insert(t.id).second) ++dup;
      if (dead.count(t.id)) ++reused;
      if (!alive.count(t.id) && t.id <= max_id) ++not_increasing;
      max_id = std::max(max_id, t.id);
    }
    for (std::uint32_t id : alive)
      if (!now.count(id)) dead.insert(id);
    alive = now;
  }
  std::printf("determinism: %zu scans, %llu IDs issued, %zu IDs retired\n", a.size(), static_cast<unsigned long long>(ids_a),
              dead.size());
  CHECK(dup == 0);
  CHECK(reused == 0);
  CHECK(not_increasing == 0);
  CHECK(dead.size() >= 3);  // the scenario really retired tracks

  // reset() keeps the ID counter: IDs after a reset are new.
  auto sc = std::make_unique<Scene>(2, 0, 41, false);
  sc->pd = 1.0;
  auto tr = make_tracker();
  MeasurementScan scan;
  FrameMotion motion;
  TrackList out;
  for (int k = 0; k < 40; ++k) {
    sc->make(k, scan, motion);
    (void)tr->step(scan, motion, out);
  }
  const auto first = good_ids(out);
  REQUIRE(first.size() == 2);
  tr->reset();
  CHECK(tr->num_tracks() == 0);
  for (int k = 40; k < 80; ++k) {
    sc->make(k, scan, motion);
    (void)tr->step(scan, motion, out);
  }
  const auto second = good_ids(out);
  REQUIRE(second.size() == 2);
  CHECK(second.front() > first.back());
}

TEST_CASE("extreme but finite inputs (huge positions, tiny/huge covariances, tiny/long dt) stay finite", "[mtt][degenerate]") {
  Scene sc(2, 5, 51, false);
  sc.pd = 1.0;
  auto tr = make_tracker();
  MeasurementScan scan;
  FrameMotion motion;
  TrackList out;
  int k = 0;
  for (; k < 40; ++k) {
    sc.make(k, scan, motion);
    (void)tr->step(scan, motion, out);
  }
  const std::vector<std::uint32_t> ids = good_ids(out);
  REQUIRE(ids.size() == 2);
  const float big = 3e38f;
  for (int j = 0; j < 40; ++j, ++k) {
    sc.make(k, scan, motion);
    Measurement m;
    m.pos = {big, -big};
    (void)scan.z.push_back(m);
    m.pos = {1e20f, 0.f};
    m.cov = Eigen::Matrix2f::Identity() * 1e30f;
    (void)scan.z.push_back(m);
    m.pos = {0.f, 0.f};
    m.cov = Eigen::Matrix2f::Identity() * 1e-30f;  // floored by meas_var_floor
    (void)scan.z.push_back(m);
    (void)tr->step(scan, motion, out);
    REQUIRE(all_finite(out));
    for (std::size_t i = 0; i < tr->num_tracks(); ++i) REQUIRE(tr->track(i).P.allFinite());
  }
  // The two targets keep their IDs (the repeated point at (0,0) is a legitimate static target
  // and may become a third track).
  const std::vector<std::uint32_t> after = good_ids(out);
  CHECK(std::includes(after.begin(), after.end(), ids.begin(), ids.end()));
  // 1 ns after the previous scan, then a 10 s gap: finite, the old tracks time out.
  scan.t_ns += 1;
  (void)tr->step(scan, motion, out);
  REQUIRE(all_finite(out));
  scan.t_ns += 10'000'000'000LL;
  scan.z.clear();
  (void)tr->step(scan, motion, out);
  REQUIRE(all_finite(out));
  CHECK(tr->num_tracks() == 0);
}
