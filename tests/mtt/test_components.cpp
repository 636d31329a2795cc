// Components of the R-RANSAC tracker: the fixed-size gated assignment against brute force, the
// constant-velocity Kalman filter against hand-derived values, the measurement window (expiry by
// age, eviction status, free measurements available until they expire), the PRNG and the WLS
// trajectory fit.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "algo/mtt/assignment.h"
#include "algo/mtt/kalman.h"
#include "algo/mtt/measurement_window.h"
#include "algo/mtt/prng.h"
#include "algo/mtt/ransac_init.h"
#include "algo/mtt/tracker.h"

using namespace kestrel::algo;
using namespace kestrel::algo::mtt;

namespace {

// Exhaustive minimum: each row takes a distinct allowed column or misses at miss_cost.
void brute(const std::vector<std::vector<double>>& c, double miss, std::size_t r, std::vector<bool>& used, double acc,
           double& best) {
  if (r == c.size()) {
    best = std::min(best, acc);
    return;
  }
  brute(c, miss, r + 1, used, acc + miss, best);
  for (std::size_t j = 0; j < c[r].size(); ++j) {
    if (used[j] || !std::isfinite(c[r][j])) continue;
    used[j] = true;
    brute(c, miss, r + 1, used, acc + c[r][j], best);
    used[j] = false;
  }
}

}  // namespace

TEST_CASE("gated assignment is optimal (brute force) on random small problems with forbidden pairs", "[mtt][components]") {
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> dim(1, 6);
  std::uniform_real_distribution<double> u(0.0, 12.0), uf(0.0, 1.0);
  auto gnn = std::make_unique<GatedAssignment<8, 8>>();
  int nontrivial = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t rows = static_cast<std::size_t>(dim(rng)), cols = static_cast<std::size_t>(dim(rng));
    const double forbid_p = uf(rng) * 0.7;
    const double miss = 2.0 + u(rng);
    std::vector<std::vector<double>> c(rows, std::vector<double>(cols, std::numeric_limits<double>::infinity()));
    REQUIRE(gnn->reset(rows, cols));
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t j = 0; j < cols; ++j)
        if (uf(rng) >= forbid_p) {
          c[i][j] = u(rng);
          gnn->set(i, j, c[i][j]);
        }
    double best = std::numeric_limits<double>::infinity();
    std::vector<bool> used(cols, false);
    brute(c, miss, 0, used, 0.0, best);
    const double total = gnn->solve(miss);
    INFO("trial " << trial << " rows " << rows << " cols " << cols);
    REQUIRE(total == Approx(best).margin(1e-9));
    // The reported assignment is feasible and costs what solve() returned.
    double sum = 0;
    std::vector<bool> taken(cols, false);
    int assigned = 0;
    for (std::size_t i = 0; i < rows; ++i) {
      const int j = gnn->result(i);
      if (j < 0) {
        sum += miss;
        continue;
      }
      REQUIRE(static_cast<std::size_t>(j) < cols);
      REQUIRE(std::isfinite(c[i][static_cast<std::size_t>(j)]));
      REQUIRE_FALSE(taken[static_cast<std::size_t>(j)]);
      taken[static_cast<std::size_t>(j)] = true;
      sum += c[i][static_cast<std::size_t>(j)];
      ++assigned;
    }
    REQUIRE(sum == Approx(total).margin(1e-9));
    if (assigned > 0 && assigned < static_cast<int>(rows)) ++nontrivial;
  }
  CHECK(nontrivial > 100);  // mixes of assigned and missed rows were exercised
  CHECK_FALSE(gnn->reset(9, 1));  // over capacity: refused
  CHECK_FALSE(gnn->reset(1, 9));
}

TEST_CASE("gated assignment: a hand-made case where greedy nearest neighbour is wrong", "[mtt][components]") {
  // Rows 0,1; cols 0,1. Greedy takes (0,0)=1 then (1,1)=10 -> 11; optimal (0,1)+(1,0) = 2+3 = 5.
  GatedAssignment<4, 4> g;
  REQUIRE(g.reset(2, 2));
  g.set(0, 0, 1.0);
  g.set(0, 1, 2.0);
  g.set(1, 0, 3.0);
  g.set(1, 1, 10.0);
  CHECK(g.solve(20.0) == Approx(5.0));
  CHECK(g.result(0) == 1);
  CHECK(g.result(1) == 0);
  // Miss cost 3.5: (0,0)+miss = 4.5 beats (0,1)+(1,0) = 5, miss+(1,0) = 6.5, both missed = 7.
  CHECK(g.solve(3.5) == Approx(4.5));
  CHECK(g.result(0) == 0);
  CHECK(g.result(1) == -1);
}

TEST_CASE("Kalman CV predict/update: one step against hand-derived values", "[mtt][components]") {
  // x = [0.1 0.2 0.5 -0.3], P = diag(1e-4, 1e-4, 1e-2, 1e-2), dt = 0.1 s, q = 0.5.
  Vec6 x;
  x << 0.1, 0.2, 0.5, -0.3, 0, 0;
  Mat6 P = Mat6::Zero();
  P.diagonal() << 1e-4, 1e-4, 1e-2, 1e-2, 0, 0;
  kf_predict(x, P, 0.1, 0.5);
  // x- = [0.1 + 0.05, 0.2 - 0.03, 0.5, -0.3]
  CHECK(x(0) == Approx(0.15).margin(1e-15));
  CHECK(x(1) == Approx(0.17).margin(1e-15));
  CHECK(x(2) == 0.5);
  CHECK(x(3) == -0.3);
  // Ppp = 1e-4 + dt^2 1e-2 + q dt^3 / 3 = 1e-4 + 1e-4 + 1.6667e-4 = 11/3 e-4
  // Ppv = dt 1e-2 + q dt^2 / 2 = 1e-3 + 2.5e-3 = 3.5e-3;  Pvv = 1e-2 + q dt = 0.06
  CHECK(P(0, 0) == Approx(11.0 / 3.0 * 1e-4).epsilon(1e-12));
  CHECK(P(1, 1) == Approx(11.0 / 3.0 * 1e-4).epsilon(1e-12));
  CHECK(P(0, 2) == Approx(3.5e-3).epsilon(1e-12));
  CHECK(P(2, 0) == Approx(3.5e-3).epsilon(1e-12));
  CHECK(P(2, 2) == Approx(0.06).epsilon(1e-12));
  CHECK(P(0, 1) == 0.0);
  CHECK(P(0, 3) == 0.0);
  CHECK(P.bottomRows<2>().isZero(0));  // CV: acceleration block stays exactly zero
  CHECK(P.rightCols<2>().isZero(0));

  // z = [0.16 0.17], R = 1e-4 I. S = 11/3e-4 + 1e-4 = 14/3 e-4; nu = [0.01 0].
  const Vec2 z(0.16, 0.17);
  const Mat2 R = Mat2::Identity() * 1e-4;
  Vec2 nu;
  Mat2 S;
  kf_innovation(x, P, z, R, nu, S);
  CHECK(nu(0) == Approx(0.01).margin(1e-15));
  CHECK(S(0, 0) == Approx(14.0 / 3.0 * 1e-4).epsilon(1e-12));
  // d2 = 1e-4 / (14/3 e-4) = 3/14
  CHECK(mahalanobis2(nu, S) == Approx(3.0 / 14.0).epsilon(1e-9));
  REQUIRE(kf_update(x, P, z, R));
  // K_p = (11/3)/(14/3) = 11/14, K_v = 3.5e-3 / (14/3 e-4) = 7.5
  CHECK(x(0) == Approx(0.15 + 11.0 / 14.0 * 0.01).epsilon(1e-12));
  CHECK(x(2) == Approx(0.5 + 7.5 * 0.01).epsilon(1e-12));
  CHECK(x(1) == Approx(0.17).epsilon(1e-12));  // zero innovation in y
  CHECK(x(3) == Approx(-0.3).epsilon(1e-12));
  // Ppp+ = (1 - 11/14) 11/3e-4 = 11/14 e-4; Ppv+ = 3/14 * 3.5e-3 = 7.5e-4; Pvv+ = 0.06 - 7.5*3.5e-3
  CHECK(P(0, 0) == Approx(11.0 / 14.0 * 1e-4).epsilon(1e-9));
  CHECK(P(0, 2) == Approx(7.5e-4).epsilon(1e-9));
  CHECK(P(2, 2) == Approx(0.03375).epsilon(1e-9));
  CHECK(P(1, 1) == Approx(11.0 / 14.0 * 1e-4).epsilon(1e-9));
  CHECK((P - P.transpose()).norm() == 0.0);

  // Non-positive-definite S: refused, state unchanged.
  const Vec6 x0 = x;
  const Mat6 P0 = P;
  CHECK_FALSE(kf_update(x, P, z, -Mat2::Identity()));
  CHECK(x == x0);
  CHECK(P == P0);
  CHECK(mahalanobis2(nu, -Mat2::Identity()) == std::numeric_limits<double>::max());
}

TEST_CASE("Kalman velocity update: one step against hand-derived values", "[mtt][components]") {
  // x = [0.1 0.2 0.5 -0.3], Ppp = 4e-4, Ppv = 1e-3 (x axis only), Pvv = 1e-2; v = [0.4 -0.3],
  // R = 1e-2 I. S_x = 2e-2, nu_x = -0.1: K_v = 0.5, K_p = 1e-3 / 2e-2 = 0.05.
  Vec6 x;
  x << 0.1, 0.2, 0.5, -0.3, 0, 0;
  Mat6 P = Mat6::Zero();
  P.diagonal() << 4e-4, 4e-4, 1e-2, 1e-2, 0, 0;
  P(0, 2) = P(2, 0) = 1e-3;
  const Mat2 R = Mat2::Identity() * 1e-2;
  REQUIRE(kf_update_velocity(x, P, Vec2(0.4, -0.3), R));
  CHECK(x(2) == Approx(0.45).epsilon(1e-12));
  CHECK(x(0) == Approx(0.1 - 0.05 * 0.1).epsilon(1e-12));  // the position follows by its correlation
  CHECK(x(3) == Approx(-0.3).epsilon(1e-12));              // zero innovation in y
  CHECK(x(1) == Approx(0.2).epsilon(1e-12));
  // Pvv+ = (1 - 0.5) 1e-2; Ppv+ = 0.5 * 1e-3; Ppp+ = 4e-4 - 0.05 * 1e-3; y: Pvv+ = 5e-3, Ppp unchanged.
  CHECK(P(2, 2) == Approx(5e-3).epsilon(1e-9));
  CHECK(P(0, 2) == Approx(5e-4).epsilon(1e-9));
  CHECK(P(0, 0) == Approx(3.5e-4).epsilon(1e-9));
  CHECK(P(3, 3) == Approx(5e-3).epsilon(1e-9));
  CHECK(P(1, 1) == Approx(4e-4).epsilon(1e-12));
  CHECK(P.bottomRows<2>().isZero(0));
  CHECK((P - P.transpose()).norm() == 0.0);
  const Vec6 x0 = x;
  const Mat6 P0 = P;
  CHECK_FALSE(kf_update_velocity(x, P, Vec2(0.4, -0.3), -Mat2::Identity()));
  CHECK(x == x0);
  CHECK(P == P0);
}

TEST_CASE("measurement window: eviction status, expiry by age, free measurements stay until they expire", "[mtt][components]") {
  auto w = std::make_unique<MeasurementWindow>(4);
  CHECK(w->capacity() == 4);
  for (int k = 0; k < 4; ++k) CHECK_FALSE(w->push_scan(100 + k));  // filling: no eviction
  CHECK(w->size() == 4);
  CHECK(w->push_scan(104));  // full: the oldest (t=100) is evicted, reported
  CHECK(w->size() == 4);
  CHECK(w->scan(0).t_ns == 104);
  CHECK(w->scan(3).t_ns == 101);
  CHECK(MeasurementWindow(0).capacity() == 1);  // clamped
  CHECK(MeasurementWindow(1000).capacity() == kMaxWindowScans);

  // set() refuses non-PD / non-finite covariances.
  WindowScan& s = w->scan(0);
  CHECK_FALSE(s.set(0, Vec2(0, 0), -Mat2::Identity()));
  CHECK_FALSE(s.set(0, Vec2(std::nan(""), 0), Mat2::Identity()));
  REQUIRE(s.set(0, Vec2(0.1, 0.2), Mat2::Identity() * 1e-4));
  REQUIRE(s.set(1, Vec2(0.3, 0.4), Mat2::Identity() * 1e-4));
  s.n = 2;
  s.n_free = 2;
  s.mark_used(1);
  s.mark_used(1);  // idempotent
  CHECK(s.n_free == 1);
  CHECK(s.ixx[0] == Approx(1e4));
  w->inflate(1e-4);  // only the free one
  CHECK(w->scan(0).cov(0)(0, 0) == Approx(2e-4));
  CHECK(w->scan(0).cov(1)(0, 0) == Approx(1e-4));
  for (int k = 0; k < 3; ++k) w->push_scan(105 + k);
  CHECK(w->scan(3).t_ns == 104);  // still there at age 3
  CHECK(w->scan(3).n_free == 1);
  w->push_scan(108);  // expires
  for (std::size_t a = 0; a < w->size(); ++a) CHECK(w->scan(a).t_ns != 104);

  // In the tracker: an isolated (unassociated) measurement stays free in the window for
  // window_scans scans, then expires; a measurement associated to a track is flagged used.
  TrackerParams p;
  p.window_scans = 6;
  auto tr = std::make_unique<Tracker>(p);
  MeasurementScan scan;
  FrameMotion motion;
  TrackList out;
  Measurement m;
  m.pos = {0.2f, -0.1f};
  m.cov = Eigen::Matrix2f::Identity() * 2.5e-5f;
  scan.t_ns = 1'000'000'000;
  (void)scan.z.push_back(m);
  (void)tr->step(scan, motion, out);
  scan.z.clear();
  for (int k = 1; k < 6; ++k) {
    scan.t_ns += 33'333'333;
    motion.valid = true;
    (void)tr->step(scan, motion, out);
    const WindowScan& old = tr->window().scan(static_cast<std::size_t>(k));
    CHECK(old.t_ns == 1'000'000'000);
    CHECK(old.n == 1);
    CHECK(old.n_free == 1);
    CHECK(old.pos(0).x() == Approx(0.2));
  }
  scan.t_ns += 33'333'333;
  (void)tr->step(scan, motion, out);
  CHECK(tr->window().size() == 6);
  for (std::size_t a = 0; a < tr->window().size(); ++a) CHECK(tr->window().scan(a).t_ns != 1'000'000'000);

  // One target, no clutter: once tracked, each scan's measurement is used by the track.
  auto tr2 = std::make_unique<Tracker>(TrackerParams{});
  scan.z.clear();
  for (int k = 0; k < 30; ++k) {
    scan.t_ns = 2'000'000'000LL + k * 33'333'333LL;
    scan.z.clear();
    m.pos = {static_cast<float>(-0.2 + 0.002 * k), 0.1f};
    (void)scan.z.push_back(m);
    motion.valid = k > 0;
    (void)tr2->step(scan, motion, out);
  }
  REQUIRE(tr2->num_tracks() == 1);
  CHECK(tr2->window().scan(0).n == 1);
  CHECK(tr2->window().scan(0).n_free == 0);
}

TEST_CASE("PCG32 is deterministic and below(n) stays in range", "[mtt][components]") {
  Pcg32 a(123), b(123), c(124);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next();
    REQUIRE(x == b.next());
    differs |= x != c.next();
  }
  CHECK(differs);
  std::vector<int> hist(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const auto v = a.below(7);
    REQUIRE(v < 7u);
    ++hist[v];
  }
  for (int h : hist) CHECK(std::abs(h - 10000) < 500);  // ~5 sigma
}

TEST_CASE("WLS trajectory fit recovers a constant-velocity line exactly", "[mtt][components]") {
  const double tau[4] = {0.0, -0.1, -0.2, -0.3};
  Vec2 z[4];
  Mat2 W[4];
  for (int i = 0; i < 4; ++i) {
    z[i] = Vec2(0.1, -0.2) + Vec2(0.3, 0.05) * tau[i];
    W[i] = Mat2::Identity() * (1e4 * (i + 1));
  }
  Vec6 th;
  REQUIRE(fit_trajectory(tau, z, W, 4, th));
  CHECK(th(0) == Approx(0.1).margin(1e-9));
  CHECK(th(1) == Approx(-0.2).margin(1e-9));
  CHECK(th(2) == Approx(0.3).margin(1e-9));
  CHECK(th(3) == Approx(0.05).margin(1e-9));
  CHECK_FALSE(fit_trajectory(tau, z, W, 1, th));  // under-determined
}

TEST_CASE("tracker reports the associated measurement's own velocity only on the scan it came in", "[mtt][components]") {
  TrackerParams p;
  Tracker trk(p);
  REQUIRE(trk.config_status() == Status::kOk);
  const Eigen::Vector2f v(0.06f, -0.02f);  // normalized per second
  TrackList out;
  auto scan_at = [&](int k, bool with, bool vel_valid) {
    MeasurementScan s;
    s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
    if (with) {
      Measurement m;
      m.pos = Eigen::Vector2f(0.1f, 0.05f) + v * (static_cast<float>(k) / 30.0f);
      m.cov = Eigen::Matrix2f::Identity() * 1e-5f;
      // What the clusters measure; it differs from the filter's velocity on purpose.
      m.vel = v + Eigen::Vector2f(0.001f * static_cast<float>(k % 3), 0.0f);
      m.vel_valid = vel_valid;
      (void)s.z.push_back(m);
    }
    return s;
  };
  int k = 0;
  for (; k < 30; ++k) {
    const MeasurementScan s = scan_at(k, true, true);
    FrameMotion fm;
    fm.valid = true;
    fm.t_ns = s.t_ns;
    fm.dt_ns = 33'333'333;
    (void)trk.step(s, fm, out);
  }
  REQUIRE(out.tracks.size() == 1);
  REQUIRE(out.tracks[0].good);
  CHECK(out.tracks[0].meas_vel_valid);
  const Eigen::Vector2f last = v + Eigen::Vector2f(0.001f * static_cast<float>((k - 1) % 3), 0.0f);
  CHECK((out.tracks[0].meas_vel - last).norm() < 1e-6f);
  CHECK((out.tracks[0].vel - out.tracks[0].meas_vel).norm() > 0.0f);  // not the filter's
  // A scan without a measurement: the track coasts, no measured velocity.
  FrameMotion fm;
  fm.valid = true;
  fm.dt_ns = 33'333'333;
  MeasurementScan s = scan_at(k, false, true);
  fm.t_ns = s.t_ns;
  (void)trk.step(s, fm, out);
  ++k;
  REQUIRE(out.tracks.size() == 1);
  CHECK_FALSE(out.tracks[0].meas_vel_valid);
  CHECK(out.tracks[0].meas_vel.isZero());
  // A measurement from a source without a velocity (the designated target's template match).
  s = scan_at(k, true, false);
  fm.t_ns = s.t_ns;
  (void)trk.step(s, fm, out);
  REQUIRE(out.tracks.size() == 1);
  CHECK(out.tracks[0].since_update_s == 0.0f);
  CHECK_FALSE(out.tracks[0].meas_vel_valid);
}

namespace {

FrameMotion still_motion(std::int64_t t_ns) {
  FrameMotion fm;
  fm.valid = true;
  fm.t_ns = t_ns;
  fm.dt_ns = 33'333'333;
  return fm;
}

}  // namespace

TEST_CASE("tracker: a measurement narrower than its track's extent counts as partial", "[mtt][components]") {
  // A target 0.1 wide moving right; then one scan sees only its left half (under a tree): the
  // box is 0.05 wide and its centre 0.025 behind. With partial_var_scale the track takes that
  // measurement with 0.25 x 0.05^2 more variance along x: it associates and moves less.
  const Eigen::Vector2f v(0.06f, 0.0f);
  auto meas = [&](int k, float width, float shift) {
    Measurement m;
    const Eigen::Vector2f c = Eigen::Vector2f(0.0f, 0.05f) + v * (static_cast<float>(k) / 30.0f);
    m.pos = c + Eigen::Vector2f(shift, 0.0f);
    m.cov = Eigen::Matrix2f::Identity() * 1e-6f;
    m.box = Box{m.pos.x() - 0.5f * width, c.y() - 0.02f, m.pos.x() + 0.5f * width, c.y() + 0.02f};
    return m;
  };
  auto run = [&](double scale, float shift, Eigen::Vector2f& before, Eigen::Vector2f& after, bool& updated) {
    TrackerParams p;
    p.partial_var_scale = scale;
    Tracker trk(p);
    REQUIRE(trk.config_status() == Status::kOk);
    TrackList out;
    int k = 0;
    for (; k < 30; ++k) {
      MeasurementScan s;
      s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
      (void)s.z.push_back(meas(k, 0.1f, 0.0f));
      (void)trk.step(s, still_motion(s.t_ns), out);
    }
    REQUIRE(out.tracks.size() == 1);
    REQUIRE(out.tracks[0].good);
    REQUIRE(trk.track(0).extent_ok);
    CHECK(trk.track(0).extent.x() == Approx(0.1).margin(1e-6));
    before = out.tracks[0].pos + out.tracks[0].vel / 30.0f;  // where the track expects it
    MeasurementScan s;
    s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
    (void)s.z.push_back(meas(k, 0.05f, shift));
    (void)trk.step(s, still_motion(s.t_ns), out);
    REQUIRE(out.tracks.size() == 1);
    updated = out.tracks[0].since_update_s == 0.0f;
    after = out.tracks[0].pos;
    // The extent shrinks slowly (extent_shrink_alpha), it is not replaced by the partial box.
    CHECK(trk.track(0).extent.x() ==
          Approx(updated ? 0.1 + p.extent_shrink_alpha * (0.05 - 0.1) : 0.1).margin(1e-6));
  };
  Eigen::Vector2f b0, a0, b1, a1;
  bool u0 = false, u1 = false;
  SECTION("a small shift: both update, the partial-aware one moves much less") {
    run(0.0, -0.004f, b0, a0, u0);
    run(0.25, -0.004f, b1, a1, u1);
    REQUIRE(u0);
    REQUIRE(u1);
    CHECK(std::abs(a0.x() - b0.x()) > 0.002f);
    CHECK(std::abs(a1.x() - b1.x()) < 0.25f * std::abs(a0.x() - b0.x()));
    CHECK(std::abs(a1.y() - a0.y()) < 1e-4f);  // the full-height axis is unchanged
  }
  SECTION("the half-width shift: outside the plain gate, inside the partial-aware one") {
    run(0.0, -0.025f, b0, a0, u0);
    run(0.25, -0.025f, b1, a1, u1);
    CHECK_FALSE(u0);
    CHECK(u1);
    CHECK(std::abs(a1.x() - b1.x()) < 0.01f);
  }
}

TEST_CASE("tracker: a merged track reports the measured velocity of the measurement it took last", "[mtt][components]") {
  // Two targets 0.01 apart (10 sigma) with the same velocity get two tracks; then only the
  // second one is measured. The first (older ID) coasts, its covariance grows, and it merges
  // with the second: the survivor keeps the older ID, and the measured velocity it reports is
  // this scan's, not the one the coasting track saw before it starved.
  TrackerParams p;
  Tracker trk(p);
  REQUIRE(trk.config_status() == Status::kOk);
  const Eigen::Vector2f v(0.05f, 0.0f);
  auto meas = [&](int k, float y) {
    Measurement m;
    m.pos = Eigen::Vector2f(0.0f, y) + v * (static_cast<float>(k) / 30.0f);
    m.cov = Eigen::Matrix2f::Identity() * 1e-6f;
    m.box = Box{m.pos.x() - 0.01f, m.pos.y() - 0.01f, m.pos.x() + 0.01f, m.pos.y() + 0.01f};
    m.vel = v + Eigen::Vector2f(0.0f, 1e-3f * static_cast<float>(k));  // a different value each scan
    m.vel_valid = true;
    return m;
  };
  TrackList out;
  int k = 0;
  std::uint32_t first_id = 0;
  for (; k < 40; ++k) {
    MeasurementScan s;
    s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
    (void)s.z.push_back(meas(k, 0.0f));
    if (k >= 10) (void)s.z.push_back(meas(k, 0.01f));  // the second target appears later
    (void)trk.step(s, still_motion(s.t_ns), out);
    if (k == 9) {
      REQUIRE(out.tracks.size() == 1);
      first_id = out.tracks[0].id;
    }
  }
  REQUIRE(first_id != 0);
  REQUIRE(out.tracks.size() == 2);
  const std::uint64_t merged_before = trk.stats().tracks_merged;
  for (; k < 70 && trk.stats().tracks_merged == merged_before; ++k) {
    MeasurementScan s;
    s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
    (void)s.z.push_back(meas(k, 0.01f));
    (void)trk.step(s, still_motion(s.t_ns), out);
  }
  REQUIRE(trk.stats().tracks_merged > merged_before);
  REQUIRE(out.tracks.size() == 1);
  CHECK(out.tracks[0].id == first_id);
  REQUIRE(out.tracks[0].meas_vel_valid);
  CHECK((out.tracks[0].meas_vel - meas(k - 1, 0.01f).vel).norm() < 1e-6f);
}

TEST_CASE("tracker: a new track takes its measurement's own velocity when the positions jump", "[mtt][components]") {
  // A car starting to move (0.04/s down the image): its first scans see only some of its features
  // labelled moving, and the box midpoint jumps by 0.03 between the early and the late scans. The
  // positions alone give R-RANSAC a velocity several times too large; every measurement carries
  // the cluster's mean flow, which is right.
  const Eigen::Vector2f v(0.0f, 0.04f);
  auto born_velocity = [&](double birth_meas_vel_var, Eigen::Vector2f& vel) {
    TrackerParams p;
    p.birth_meas_vel_var = birth_meas_vel_var;
    Tracker trk(p);
    REQUIRE(trk.config_status() == Status::kOk);
    TrackList out;
    for (int k = 0; k < 40; ++k) {
      MeasurementScan s;
      s.t_ns = static_cast<std::int64_t>(k) * 33'333'333;
      Measurement m;
      m.pos = Eigen::Vector2f(0.0f, 0.1f) + v * (static_cast<float>(k) / 30.0f) +
              Eigen::Vector2f(0.0f, k < 4 ? -0.015f : 0.015f);
      m.cov = Eigen::Matrix2f::Identity() * 1e-4f;
      m.vel = v;
      m.vel_valid = true;
      m.box = Box{m.pos.x() - 0.04f, m.pos.y() - 0.04f, m.pos.x() + 0.04f, m.pos.y() + 0.04f};
      (void)s.z.push_back(m);
      (void)trk.step(s, still_motion(s.t_ns), out);
      if (trk.num_tracks() > 0) {
        vel = trk.track(0).x.segment<2>(2).cast<float>();
        return k;
      }
    }
    return -1;
  };
  Eigen::Vector2f off, on;
  const int k_off = born_velocity(0.0, off);
  const int k_on = born_velocity(4e-4, on);
  REQUIRE(k_off >= 0);
  REQUIRE(k_on == k_off);  // the birth itself is the positions' (R-RANSAC), unchanged
  const float err_off = (off - v).norm(), err_on = (on - v).norm();
  CHECK(err_off > 0.05f);  // positions only: the jump is taken for motion
  CHECK(err_on < 0.25f * err_off);
}
