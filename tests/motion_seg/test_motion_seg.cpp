// Tests for algo/motion_seg: the paper's two-test rule on generic motion, the plane + parallax
// classifier on the issue-9 scenes (camera translating along the target's direction, static
// structure up to 15 m), the paper rule measured on the same scenes, statuses and allocations.
//
// Metrics (gross outliers are in the data, so H and E are estimated robustly, but are left out
// of the precision / recall figures: whether a wrong KLT match is "moving" is not a property of
// the scene geometry; the tracker's forward-backward check is the filter for them):
//   recall    = true movers labelled kMoving / true movers whose true homography residual is
//               >= 2 px (a mover without apparent motion cannot be seen by any rule)
//   R_off     = the same over movers >= 2 px off their true epipolar line (what the paper's
//               epipolar test can see at all)
//   precision = true movers labelled kMoving / all non-outlier points labelled kMoving
//               (ground or static structure labelled kMoving counts against it)
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "algo/motion_seg/motion_seg.h"
#include "tests/geometry/scene.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using kestrel::test::PointClass;
using kestrel::test::SceneParams;
using kestrel::test::TwoViewScene;

namespace {

constexpr double kF = 500.0;

struct Counts {
  long tp = 0, fp = 0, fp_structure = 0, eligible = 0, n_structure_moving = 0, n_structure = 0;
  long tp_off = 0, eligible_off = 0;  // movers >= 2 px off their true epipolar line
  double recall_off_epipolar() const { return eligible_off > 0 ? double(tp_off) / double(eligible_off) : 1.0; }
  double precision() const { return tp + fp > 0 ? double(tp) / double(tp + fp) : 1.0; }
  double recall() const { return eligible > 0 ? double(tp) / double(eligible) : 1.0; }
  double structure_static_rate() const {
    return n_structure > 0 ? 1.0 - double(n_structure_moving) / double(n_structure) : 1.0;
  }
};

MotionSegParams seg_params(MotionSegMode mode) {
  MotionSegParams p;
  p.mode = mode;
  p.eta1 = 2.0 / kF;
  p.eta2 = 1.5 / kF;
  p.noise_sigma = 0.5 / kF;
  return p;
}

struct Pipeline {
  HomographyResult h;
  EssentialResult e;
};

// Runs H + E + both classifiers on a scene and accumulates the counts of each.
// Attitude-derived ground normal with a 1 deg error (mount calibration, attitude noise).
Eigen::Vector3d noisy_normal(const TwoViewScene& s, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed * 7919u));
  const Eigen::Matrix3d dR = kestrel::test::random_rotation(rng, 1.0);
  return (dR * s.n).normalized();
}

void run(const TwoViewScene& s, bool use_height, Counts& paper, Counts& ours, std::uint64_t seed,
         bool use_normal = true) {
  static Pipeline pl;
  const auto prev = s.prev(), cur = s.cur();
  RansacParams hp;
  hp.threshold = 2.0 / kF;
  hp.seed = seed;
  RansacParams ep;
  ep.threshold = 1.0 / kF;
  ep.seed = seed;
  REQUIRE(estimate_homography(prev, cur, hp, pl.h) == GeometryStatus::kOk);
  REQUIRE(estimate_essential(prev, cur, ep, pl.e) == GeometryStatus::kOk);
  MotionContext ctx;
  if (use_height) {
    ctx.height_m = s.d;
    ctx.height_valid = true;
  }
  if (use_normal) {
    ctx.ground_normal_cam = noisy_normal(s, seed);
    ctx.normal_valid = true;
  }
  std::vector<MotionLabel> lp(prev.size()), lo(prev.size());
  MotionSegStats st;
  REQUIRE(classify_motion(prev, cur, pl.h, &pl.e, seg_params(MotionSegMode::kPaperTwoTest), ctx, lp, &st) ==
          MotionSegStatus::kOk);
  REQUIRE(classify_motion(prev, cur, pl.h, &pl.e, seg_params(MotionSegMode::kPlaneParallax), ctx, lo, &st) ==
          MotionSegStatus::kOk);
  REQUIRE((st.source == ParallaxSource::kEssential || st.source == ParallaxSource::kNormalPrior));
  // The recovered plane normal is the true "down" direction (within 8 deg), t~ the true t / d.
  CHECK(st.normal.dot(s.n) > 0.98);
  CHECK((st.t_over_d - s.t / s.d).norm() < 0.2 * (s.t / s.d).norm() + 2e-3);
  Eigen::Matrix3d tx;
  tx << 0, -s.t.z(), s.t.y(), s.t.z(), 0, -s.t.x(), -s.t.y(), s.t.x(), 0;
  const Eigen::Matrix3d E_true = tx * s.R;
  for (std::size_t i = 0; i < s.pts.size(); ++i) {
    const auto& c = s.pts[i];
    if (c.cls == PointClass::kOutlier) continue;
    const double true_res = homography_transfer_error(s.H, c.prev_true, c.cur_true) * kF;
    const double true_epi = sampson_distance(E_true, c.prev_true, c.cur_true) * kF;
    for (int k = 0; k < 2; ++k) {
      Counts& C = k == 0 ? paper : ours;
      const bool moving = (k == 0 ? lp[i] : lo[i]) == MotionLabel::kMoving;
      if (c.cls == PointClass::kMover) {
        if (true_res >= 2.0) {
          ++C.eligible;
          if (moving) ++C.tp;
        }
        if (true_epi >= 2.0) {
          ++C.eligible_off;
          if (moving) ++C.tp_off;
        }
      } else if (moving) {
        ++C.fp;
        if (c.cls == PointClass::kStructure) ++C.fp_structure;
      }
      if (c.cls == PointClass::kStructure) {
        ++C.n_structure;
        if (moving) ++C.n_structure_moving;
      }
    }
  }
}

SceneParams issue9_scene(double height_m, double alpha) {
  SceneParams sp;
  sp.height_m = height_m;
  sp.cam_velocity_mps = Eigen::Vector3d(0, 10, 0);  // north, along the heading
  sp.target_velocity_mps = alpha * sp.cam_velocity_mps;
  sp.max_rotation_deg = 0.5;
  sp.n_ground = 250;
  sp.n_structure = 120;
  sp.max_structure_m = 15;
  sp.n_mover = 60;
  sp.n_targets = 2;
  sp.n_outlier = 70;
  return sp;
}

void report(const char* name, const Counts& paper, const Counts& ours) {
  std::printf("%-52s paper: P %.3f R %.3f R_off %.3f (struct->mov %ld) | plane+parallax: P %.3f R %.3f "
              "R_off %.3f (struct->mov %ld) [movers %ld, off-line %ld, structure %ld]\n",
              name, paper.precision(), paper.recall(), paper.recall_off_epipolar(), paper.fp_structure,
              ours.precision(), ours.recall(), ours.recall_off_epipolar(), ours.fp_structure, ours.eligible,
              ours.eligible_off, ours.n_structure);
}

}  // namespace

TEST_CASE("paper rule: precision and recall >= 0.9 on generic motion", "[motion_seg]") {
  Counts paper, ours;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    SceneParams sp;
    sp.height_m = 10 + 10 * (seed % 4);
    sp.max_rotation_deg = 2.0;
    // Generic: camera moves sideways/forward with a random heading, targets with random headings.
    const double a = 0.7 * seed;
    sp.cam_velocity_mps = Eigen::Vector3d(8 * std::cos(a), 8 * std::sin(a), 0);
    sp.random_target_velocity = true;
    sp.n_targets = 3;
    sp.n_mover = 60;
    sp.n_structure = 100;
    sp.min_structure_m = 3;
    sp.n_ground = 250;
    sp.n_outlier = 90;
    auto s = kestrel::test::make_two_view(sp, seed);
    // Keep only structure whose true parallax is >= 2 px (the condition of the requirement).
    std::vector<kestrel::test::Correspondence> keep;
    for (const auto& c : s.pts)
      if (c.cls != PointClass::kStructure || homography_transfer_error(s.H, c.prev_true, c.cur_true) * kF >= 2.0)
        keep.push_back(c);
    s.pts = keep;
    run(s, true, paper, ours, seed);
  }
  report("generic motion (paper's regime)", paper, ours);
  // The paper's rule is evaluated on what it can see: movers >= 2 px off their epipolar line
  // (random headings include some nearly along it; those are issue 9's case).
  REQUIRE(paper.precision() >= 0.9);
  REQUIRE(paper.recall_off_epipolar() >= 0.9);
  // The plane + parallax rule keeps the paper's behaviour here.
  REQUIRE(ours.precision() >= 0.9);
  REQUIRE(ours.recall() >= 0.9);
}

TEST_CASE("issue 9: targets moving along the camera's translation", "[motion_seg][issue9]") {
  struct Case {
    const char* name;
    double height, alpha;
  };
  const Case cases[] = {
      {"same direction, half speed, h 10-40 m", -1, 0.5},
      {"same direction, equal speed (following), h 10-40 m", -1, 1.0},
      {"same direction, 1.5x speed, h 10-40 m", -1, 1.5},
      {"against, 2x speed, h 30 m", 30, -2.0},
  };
  for (const auto& cs : cases) {
    Counts paper, ours;
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
      const double h = cs.height > 0 ? cs.height : 10.0 + 10.0 * (seed % 4);
      const auto s = kestrel::test::make_two_view(issue9_scene(h, cs.alpha), 1000 + seed);
      run(s, true, paper, ours, seed);
    }
    report(cs.name, paper, ours);
    CHECK(ours.recall() >= 0.9);
    CHECK(ours.precision() >= 0.9);
    CHECK(ours.structure_static_rate() >= 0.9);
    // The paper's rule misses these targets (they satisfy the epipolar constraint).
    CHECK(paper.recall() < 0.5);
  }
}

TEST_CASE("issue 9: following without any context (no height)", "[motion_seg][issue9]") {
  Counts paper, ours;
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    const auto s = kestrel::test::make_two_view(issue9_scene(10.0 + 10.0 * (seed % 4), 1.0), 2000 + seed);
    run(s, false, paper, ours, seed, false);
  }
  report("following, no height, no attitude known", paper, ours);
  REQUIRE(ours.recall() >= 0.9);
  REQUIRE(ours.precision() >= 0.9);
}

// A nearly planar scene leaves E with the homography's two-fold ambiguity; on real footage
// (car14) E's pose is the wrong twin in ~15 % of the frames, and with the wrong plane the
// followed car looks like static structure. Here E is replaced by the exact wrong twin of the
// true (R, t / d, n); a coarse "down" prior (20 deg off, e.g. the mount's nominal down on a
// tilted vehicle) must make the classifier take the other solution.
TEST_CASE("plane ambiguity: a coarse down prior picks the right homography twin", "[motion_seg][issue9]") {
  SceneParams sp = issue9_scene(40.0, 0.5);  // half speed, same direction, 40 m
  sp.n_structure = 0;
  sp.n_outlier = 0;
  const auto s = kestrel::test::make_two_view(sp, 4242);
  const auto prev = s.prev(), cur = s.cur();
  static HomographyResult h;
  static EssentialResult e;
  RansacParams hp;
  hp.threshold = 2.0 / kF;
  REQUIRE(estimate_homography(prev, cur, hp, h) == GeometryStatus::kOk);
  // The twin of H = R + t n^T (t = t_true / d): n' = b / |b|, u' = |b| n - |t|^2 n' / 2,
  // R' = H (I + u' n'^T)^-1, t' = R' u', with u = R^T t, b = u + |t|^2 n / 2.
  const Eigen::Vector3d t = s.t / s.d, n = s.n;
  const Eigen::Vector3d u = s.R.transpose() * t, b = u + 0.5 * t.squaredNorm() * n;
  const Eigen::Vector3d n2 = b.normalized(), u2 = b.norm() * n - 0.5 * t.squaredNorm() * n2;
  const Eigen::Matrix3d Hs = s.R + t * n.transpose();
  const Eigen::Matrix3d R2 = Hs * (Eigen::Matrix3d::Identity() + u2 * n2.transpose()).inverse();
  const Eigen::Vector3d t2 = R2 * u2;
  REQUIRE((R2.transpose() * R2 - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  REQUIRE(std::fabs(n2.dot(n)) < 0.9);  // a genuinely different plane
  Eigen::Matrix3d tx;
  tx << 0, -t2.z(), t2.y(), t2.z(), 0, -t2.x(), -t2.y(), t2.x(), 0;
  e.E = tx * R2;
  e.E *= std::sqrt(2.0) / e.E.norm();
  e.R = R2;
  e.t = t2.normalized();
  e.pose_valid = true;
  e.status = GeometryStatus::kOk;
  e.num_points = prev.size();
  e.num_inliers = prev.size();
  for (std::size_t i = 0; i < prev.size(); ++i) e.inlier[i] = 1;

  const MotionSegParams p = seg_params(MotionSegMode::kPlaneParallax);
  auto recall = [&](const std::vector<MotionLabel>& l) {
    long mv = 0, hit = 0;
    for (std::size_t i = 0; i < s.pts.size(); ++i)
      if (s.pts[i].cls == PointClass::kMover && homography_transfer_error(s.H, s.pts[i].prev_true, s.pts[i].cur_true) * kF >= 2.0) {
        ++mv;
        hit += l[i] == MotionLabel::kMoving;
      }
    return mv > 0 ? double(hit) / double(mv) : 1.0;
  };
  std::vector<MotionLabel> l(prev.size());
  MotionSegStats st;
  // No prior: the wrong twin is used.
  REQUIRE(classify_motion(prev, cur, h, &e, p, MotionContext{}, l, &st) == MotionSegStatus::kOk);
  const double r_none = recall(l), n_none = std::fabs(st.normal.dot(n));
  // Coarse prior 20 deg off the true down.
  MotionContext ctx;
  ctx.ground_normal_cam = Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) * n;
  ctx.normal_valid = true;
  ctx.normal_coarse = true;
  REQUIRE(classify_motion(prev, cur, h, &e, p, ctx, l, &st) == MotionSegStatus::kOk);
  const double r_prior = recall(l);
  std::printf("plane ambiguity (E = wrong twin, target at half speed, 40 m): mover recall without prior %.3f (|n.n_true| %.3f), "
              "with a 20 deg-off coarse prior %.3f (|n.n_true| %.3f)\n",
              r_none, n_none, r_prior, std::fabs(st.normal.dot(n)));
  CHECK(n_none < 0.9);
  CHECK(std::fabs(st.normal.dot(n)) > 0.995);
  CHECK((st.t_over_d - t).norm() < 0.1 * t.norm());
  CHECK(r_prior >= 0.9);
  CHECK(r_prior > r_none);
}

TEST_CASE("issue 9: the against-direction ambiguity is reported, not hidden", "[motion_seg][issue9]") {
  // A target moving against the camera at speed ratio a looks exactly like a static point at
  // height ratio a / (1 + a) in any number of views; it is detectable only when that height
  // exceeds the tallest expected structure. Measured and printed at every altitude; asserted
  // only where the geometry allows it (15 m / h < 0.5 - margin).
  for (double h : {10.0, 20.0, 30.0, 40.0}) {
    Counts paper, ours;
    for (std::uint32_t seed = 1; seed <= 8; ++seed) {
      const auto s = kestrel::test::make_two_view(issue9_scene(h, -1.0), 3000 + seed);
      run(s, true, paper, ours, seed);
    }
    char name[64];
    std::snprintf(name, sizeof name, "against, equal speed, h %.0f m", h);
    report(name, paper, ours);
    CHECK(ours.structure_static_rate() >= 0.9);
    if (h >= 40) CHECK(ours.recall() >= 0.8);
  }
}

TEST_CASE("context fallback: velocity, height and normal without E", "[motion_seg]") {
  const auto s = kestrel::test::make_two_view(issue9_scene(20, 1.0), 77);
  const auto prev = s.prev(), cur = s.cur();
  static HomographyResult h;
  RansacParams hp;
  hp.threshold = 2.0 / kF;
  REQUIRE(estimate_homography(prev, cur, hp, h) == GeometryStatus::kOk);
  MotionContext ctx;
  ctx.height_m = s.d;
  ctx.height_valid = true;
  ctx.dt_s = 0.1;
  ctx.velocity_cam_mps = s.prev_pose.R_wc.transpose() * Eigen::Vector3d(0, 10, 0);
  ctx.velocity_valid = true;
  ctx.R_prior = s.R;
  ctx.rotation_valid = true;
  ctx.ground_normal_cam = s.n;
  ctx.normal_valid = true;
  std::vector<MotionLabel> l(prev.size());
  MotionSegStats st;
  REQUIRE(classify_motion(prev, cur, h, nullptr, seg_params(MotionSegMode::kPlaneParallax), ctx, l, &st) ==
          MotionSegStatus::kOk);
  REQUIRE(st.source == ParallaxSource::kContext);  // gyro rotation valid: full metric context
  REQUIRE((st.t_over_d - s.t / s.d).norm() < 1e-9);
  long tp = 0, movers = 0, fp = 0;
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (s.pts[i].cls == PointClass::kMover) {
      ++movers;
      tp += l[i] == MotionLabel::kMoving;
    } else if (s.pts[i].cls != PointClass::kOutlier) {
      fp += l[i] == MotionLabel::kMoving;
    }
  }
  REQUIRE(tp >= 0.9 * movers);
  REQUIRE(fp <= 0.1 * tp);
}

TEST_CASE("classifier statuses on bad input", "[motion_seg]") {
  const auto s = kestrel::test::make_two_view(issue9_scene(20, 1.0), 5);
  std::vector<Eigen::Vector2d> prev = s.prev(), cur = s.cur();
  static HomographyResult h;
  static EssentialResult e;
  RansacParams rp;
  rp.threshold = 2.0 / kF;
  REQUIRE(estimate_homography(prev, cur, rp, h) == GeometryStatus::kOk);
  rp.threshold = 1.0 / kF;
  REQUIRE(estimate_essential(prev, cur, rp, e) == GeometryStatus::kOk);
  const auto P = seg_params(MotionSegMode::kPlaneParallax);
  std::vector<MotionLabel> l(prev.size());
  std::vector<MotionLabel> short_l(prev.size() - 1);
  REQUIRE(classify_motion(prev, cur, h, &e, P, {}, short_l) == MotionSegStatus::kSizeMismatch);
  HomographyResult bad;
  bad.status = GeometryStatus::kDegenerate;
  MotionSegStats st;
  REQUIRE(classify_motion(prev, cur, bad, &e, P, {}, l, &st) == MotionSegStatus::kNoHomography);
  for (auto x : l) REQUIRE(x == MotionLabel::kUnknown);
  REQUIRE(st.n_unknown == l.size());
  auto badp = P;
  badp.eta1 = -1;
  REQUIRE(classify_motion(prev, cur, h, &e, badp, {}, l) == MotionSegStatus::kInvalidParams);
  badp = P;
  badp.max_height_ratio = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(classify_motion(prev, cur, h, &e, badp, {}, l) == MotionSegStatus::kInvalidParams);
  // No E and no context: the homography test alone, status says so.
  REQUIRE(classify_motion(prev, cur, h, nullptr, P, {}, l) == MotionSegStatus::kNoEpipolar);
  REQUIRE(classify_motion(prev, cur, h, nullptr, seg_params(MotionSegMode::kPaperTwoTest), {}, l) ==
          MotionSegStatus::kNoEpipolar);
  // Non-finite points are kUnknown, the rest still classified; parallax output never NaN.
  prev[3].x() = std::numeric_limits<double>::quiet_NaN();
  cur[9].y() = std::numeric_limits<double>::infinity();
  std::vector<ParallaxMeasurement> pm(prev.size());
  REQUIRE(classify_motion(prev, cur, h, &e, P, {}, l, &st, pm) == MotionSegStatus::kOk);
  REQUIRE(l[3] == MotionLabel::kUnknown);
  REQUIRE(l[9] == MotionLabel::kUnknown);
  REQUIRE(st.n_unknown == 2);
  for (const auto& m : pm) {
    REQUIRE(std::isfinite(m.gamma));
    REQUIRE(std::isfinite(m.rho));
    REQUIRE(std::isfinite(m.gamma_sigma));
  }
  // Pure rotation (no translation): kNoTranslation, and ground stays static.
  SceneParams sp;
  sp.cam_velocity_mps.setZero();
  sp.n_outlier = 0;
  const auto sr = kestrel::test::make_two_view(sp, 8);
  const auto pr = sr.prev(), cr = sr.cur();
  static HomographyResult hr;
  static EssentialResult er;
  rp.threshold = 2.0 / kF;
  REQUIRE(estimate_homography(pr, cr, rp, hr) == GeometryStatus::kOk);
  rp.threshold = 1.0 / kF;
  estimate_essential(pr, cr, rp, er);
  std::vector<MotionLabel> lr(pr.size());
  const auto str = classify_motion(pr, cr, hr, &er, P, {}, lr, &st);
  REQUIRE((str == MotionSegStatus::kNoTranslation || str == MotionSegStatus::kOk));
  REQUIRE(st.n_moving <= pr.size() / 50);
}

TEST_CASE("classifier makes no heap allocation", "[motion_seg][alloc]") {
  const auto s = kestrel::test::make_two_view(issue9_scene(20, 1.0), 6);
  const auto prev = s.prev(), cur = s.cur();
  static HomographyResult h;
  static EssentialResult e;
  RansacParams rp;
  rp.threshold = 2.0 / kF;
  std::vector<MotionLabel> l(prev.size());
  std::vector<ParallaxMeasurement> pm(prev.size());
  MotionSegStats st;
  MotionContext ctx;
  ctx.height_m = 20;
  ctx.height_valid = true;
  MotionSegStatus r1{}, r2{};
  REQUIRE_NO_ALLOC(estimate_homography(prev, cur, rp, h); estimate_essential(prev, cur, rp, e);
                   r1 = classify_motion(prev, cur, h, &e, seg_params(MotionSegMode::kPlaneParallax), ctx, l, &st, pm);
                   r2 = classify_motion(prev, cur, h, &e, seg_params(MotionSegMode::kPaperTwoTest), ctx, l, &st));
  REQUIRE(r1 == MotionSegStatus::kOk);
  REQUIRE(r2 == MotionSegStatus::kOk);
}
