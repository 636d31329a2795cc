// Tests for algo/geometry: 4-point homography and 5-point essential minimal solvers, their
// RANSAC estimators (accuracy against the noise floor and against calib3d as an oracle),
// statuses on degenerate input, determinism and zero heap allocations.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "algo/geometry/essential.h"
#include "algo/geometry/homography.h"
#include "tests/geometry/scene.h"
#include "tests/support/alloc_guard.h"

#ifdef KESTREL_HAVE_CALIB3D
#include <opencv2/calib3d.hpp>
#endif

using namespace kestrel::algo;
using kestrel::test::PointClass;
using kestrel::test::SceneParams;
using kestrel::test::TwoViewScene;

namespace {

constexpr double kF = 500.0;

RansacParams h_params(std::uint64_t seed = 7) {
  RansacParams p;
  p.threshold = 2.0 / kF;  // 2 px
  p.seed = seed;
  return p;
}
RansacParams e_params(std::uint64_t seed = 7) {
  RansacParams p;
  p.threshold = 1.0 / kF;  // 1 px Sampson
  p.seed = seed;
  return p;
}

double rms_transfer(const Eigen::Matrix3d& H, const TwoViewScene& s, bool noisy) {
  double ss = 0;
  int n = 0;
  for (const auto& c : s.pts) {
    if (c.cls != PointClass::kGround) continue;
    const double e = noisy ? homography_transfer_error(H, c.prev, c.cur)
                           : homography_transfer_error(H, c.prev_true, c.cur_true);
    ss += e * e;
    ++n;
  }
  return std::sqrt(ss / n);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

SceneParams e_scene() {
  SceneParams sp;
  sp.n_ground = 250;
  sp.n_structure = 100;
  sp.n_outlier = 150;  // 30 % of 500
  sp.max_rotation_deg = 2.0;
  return sp;
}

}  // namespace

TEST_CASE("prng: deterministic and roughly uniform", "[geometry]") {
  Prng a(42), b(42), c(43);
  int hist[10] = {};
  bool differs = false;
  for (int i = 0; i < 10000; ++i) {
    const auto x = a.below(10);
    REQUIRE(x == b.below(10));
    differs |= x != c.below(10);
    ++hist[x];
  }
  REQUIRE(differs);
  for (int h : hist) REQUIRE(std::abs(h - 1000) < 150);
  REQUIRE(ransac_iterations_needed(0.7, 4, 0.999, 1000) == 26);
  REQUIRE(ransac_iterations_needed(0.0, 4, 0.999, 1000) == 1000);
  REQUIRE(ransac_iterations_needed(1.0, 4, 0.999, 1000) == 1);
}

// The seeded scenes the geometry and motion-segmentation limits were set on are the same on
// every target: only the last bits may differ (FMA contraction, libm), not which random draw
// went where. The reference values are x86-64's.
TEST_CASE("scene: a seed makes the same scene on every architecture", "[geometry]") {
  SceneParams sp;
  sp.n_structure = 40;
  sp.n_mover = 20;
  sp.n_outlier = 10;
  sp.random_target_velocity = true;
  const auto s = kestrel::test::make_two_view(sp, 7);
  REQUIRE(s.pts.size() == 420);
  struct Ref {
    std::size_t i;
    PointClass cls;
    double px, py, cx, cy;
  };
  const Ref refs[] = {
      {0, PointClass::kGround, 0.2921870673114792, -0.43056162940555731, 0.30316066947956133, -0.42183530912660638},
      {1, PointClass::kMover, 0.16110380489744716, -0.14337158302883302, 0.16093713590597511, -0.12069999403082957},
      {2, PointClass::kGround, -0.038403119052593027, 0.14967451250000469, -0.035738935937265133, 0.18087988973247665},
      {419, PointClass::kGround, -0.5290132839076247, -0.22695345868381103, -0.53293719112882454, -0.21158840925586717},
  };
  for (const auto& r : refs) {
    const auto& c = s.pts[r.i];
    CHECK(c.cls == r.cls);
    CHECK(std::fabs(c.prev.x() - r.px) < 1e-12);
    CHECK(std::fabs(c.prev.y() - r.py) < 1e-12);
    CHECK(std::fabs(c.cur.x() - r.cx) < 1e-12);
    CHECK(std::fabs(c.cur.y() - r.cy) < 1e-12);
  }
  CHECK(std::fabs(s.R(0, 1) - -0.0029719236603951557) < 1e-12);
  CHECK(std::fabs(s.t.x() - -0.0052671874392182377) < 1e-12);
}

TEST_CASE("homography: 4-point solver is exact on noise-free points", "[geometry]") {
  SceneParams sp;
  sp.sigma_px = 0;
  sp.n_outlier = 0;
  sp.n_ground = 40;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const auto s = kestrel::test::make_two_view(sp, seed);
    Eigen::Vector2d p[4], c[4];
    for (int i = 0; i < 4; ++i) {
      p[i] = s.pts[i].prev;
      c[i] = s.pts[i].cur;
    }
    Eigen::Matrix3d H;
    REQUIRE(homography_from_4(p, c, H));
    REQUIRE((H - s.H).norm() < 1e-8);
  }
  // Collinear triple and coincident points are rejected.
  Eigen::Vector2d p[4] = {{0, 0}, {0.1, 0.1}, {0.2, 0.2}, {0.1, -0.1}};
  Eigen::Vector2d c[4] = {{0, 0}, {0.1, 0.1}, {0.2, 0.25}, {0.1, -0.1}};
  Eigen::Matrix3d H;
  REQUIRE_FALSE(homography_from_4(p, c, H));
  REQUIRE(H.isIdentity());
  Eigen::Vector2d q[4] = {{0, 0}, {0, 0}, {0.2, 0.2}, {0.1, -0.1}};
  REQUIRE_FALSE(homography_from_4(q, c, H));
}

TEST_CASE("homography: RANSAC reaches the noise floor with 30 % outliers", "[geometry]") {
  SceneParams sp;  // 350 ground + 150 outliers, 0.5 px noise, f = 500, h = 20 m, pitch 45
  std::vector<double> ratio;
  int recall_ok = 0;
  for (std::uint32_t seed = 100; seed < 120; ++seed) {
    sp.height_m = 10 + (seed % 4) * 10;
    const auto s = kestrel::test::make_two_view(sp, seed);
    const auto prev = s.prev(), cur = s.cur();
    HomographyResult r;
    REQUIRE(estimate_homography(prev, cur, h_params(seed), r) == GeometryStatus::kOk);
    REQUIRE(r.H(2, 2) == Approx(1.0));
    const double est = rms_transfer(r.H, s, true), truth = rms_transfer(s.H, s, true);
    ratio.push_back(est / truth);
    // Noise-free ground points: the estimate is well below the per-point noise (0.5 px).
    REQUIRE(rms_transfer(r.H, s, false) * kF < 0.3);
    int tp = 0, n_ground = 0, fp = 0;
    for (std::size_t i = 0; i < s.pts.size(); ++i) {
      if (s.pts[i].cls == PointClass::kGround) {
        ++n_ground;
        tp += r.inlier[i];
      } else {
        fp += r.inlier[i];
      }
    }
    if (tp > 0.95 * n_ground && fp < 5) ++recall_ok;  // 2 px threshold = 2.8 sigma of the transfer noise
  }
  const double worst = *std::max_element(ratio.begin(), ratio.end());
  std::printf("homography: RMS transfer / true-H RMS on noisy ground points: median %.4f worst %.4f\n",
              median(ratio), worst);
  REQUIRE(worst <= 1.2);
  REQUIRE(recall_ok >= 19);
}

TEST_CASE("essential: 5-point solver recovers the true E on noise-free points", "[geometry]") {
  SceneParams sp = e_scene();
  sp.sigma_px = 0;
  sp.n_outlier = 0;
  int found = 0;
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    const auto s = kestrel::test::make_two_view(sp, seed);
    Eigen::Matrix3d Et = kestrel::test::TwoViewScene{}.R;  // placeholder init
    Eigen::Matrix3d tx;
    tx << 0, -s.t.z(), s.t.y(), s.t.z(), 0, -s.t.x(), -s.t.y(), s.t.x(), 0;
    Et = tx * s.R;
    Et *= std::sqrt(2.0) / Et.norm();
    // Pick 5 points spread over the scene (ground and structure).
    Eigen::Vector2d p[5], c[5];
    for (int i = 0; i < 5; ++i) {
      p[i] = s.pts[i * 7].prev;
      c[i] = s.pts[i * 7].cur;
    }
    std::array<Eigen::Matrix3d, 10> Es;
    const int m = essential_from_5(p, c, Es);
    REQUIRE(m >= 1);
    REQUIRE(m <= 10);
    double best = 1e9;
    for (int k = 0; k < m; ++k) best = std::min({best, (Es[k] - Et).norm(), (Es[k] + Et).norm()});
    // Every returned solution satisfies the 5 epipolar constraints and the trace constraint.
    for (int k = 0; k < m; ++k) {
      for (int i = 0; i < 5; ++i) REQUIRE(std::fabs(c[i].homogeneous().dot(Es[k] * p[i].homogeneous())) < 1e-8);
      const Eigen::Matrix3d M = 2 * Es[k] * Es[k].transpose() * Es[k] - (Es[k] * Es[k].transpose()).trace() * Es[k];
      REQUIRE(M.norm() < 1e-7);
    }
    if (best < 1e-6) ++found;
  }
  REQUIRE(found == 30);
}

TEST_CASE("essential: RANSAC median rotation error <= 0.2 deg at 500 points, 30 % outliers", "[geometry]") {
  const SceneParams sp = e_scene();
  std::vector<double> rot, tra;
  int pose_valid = 0;
  for (std::uint32_t seed = 200; seed < 230; ++seed) {
    const auto s = kestrel::test::make_two_view(sp, seed);
    const auto prev = s.prev(), cur = s.cur();
    EssentialResult r;
    REQUIRE(estimate_essential(prev, cur, e_params(seed), r) == GeometryStatus::kOk);
    REQUIRE(std::fabs(r.E.norm() - std::sqrt(2.0)) < 1e-9);
    pose_valid += r.pose_valid;
    rot.push_back(kestrel::test::rotation_angle_deg(r.R, s.R));
    tra.push_back(std::acos(std::clamp(r.t.dot(s.t.normalized()), -1.0, 1.0)) * 180 / M_PI);
    int fp = 0;
    for (std::size_t i = 0; i < s.pts.size(); ++i) fp += s.pts[i].cls == PointClass::kOutlier && r.inlier[i];
    REQUIRE(fp < 10);
  }
  std::printf("essential: median rotation error %.4f deg, median translation direction error %.3f deg\n",
              median(rot), median(tra));
  REQUIRE(pose_valid == 30);
  REQUIRE(median(rot) <= 0.2);
  REQUIRE(median(tra) <= 3.0);  // signed: the cheirality test picked the right sign
}

#ifdef KESTREL_HAVE_CALIB3D
TEST_CASE("calib3d oracle: equal or better accuracy than findHomography / findEssentialMat", "[geometry]") {
  std::vector<double> ours_h, cv_h, ours_r, cv_r;
  for (std::uint32_t seed = 300; seed < 320; ++seed) {
    const auto sh = kestrel::test::make_two_view(SceneParams{}, seed);
    const auto s = kestrel::test::make_two_view(e_scene(), seed);
    {
      const auto prev = sh.prev(), cur = sh.cur();
      HomographyResult r;
      REQUIRE(estimate_homography(prev, cur, h_params(seed), r) == GeometryStatus::kOk);
      std::vector<cv::Point2d> a, b;
      for (std::size_t i = 0; i < prev.size(); ++i) {
        a.emplace_back(prev[i].x(), prev[i].y());
        b.emplace_back(cur[i].x(), cur[i].y());
      }
      cv::Mat Hcv = cv::findHomography(a, b, cv::RANSAC, 2.0 / kF, cv::noArray(), 2000, 0.999);
      REQUIRE(!Hcv.empty());
      Eigen::Matrix3d H;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) H(i, j) = Hcv.at<double>(i, j);
      ours_h.push_back(rms_transfer(r.H, sh, false));
      cv_h.push_back(rms_transfer(H, sh, false));
    }
    {
      const auto prev = s.prev(), cur = s.cur();
      EssentialResult r;
      REQUIRE(estimate_essential(prev, cur, e_params(seed), r) == GeometryStatus::kOk);
      std::vector<cv::Point2d> a, b;
      for (std::size_t i = 0; i < prev.size(); ++i) {
        a.emplace_back(prev[i].x(), prev[i].y());
        b.emplace_back(cur[i].x(), cur[i].y());
      }
      cv::Mat mask;
      cv::Mat Ecv = cv::findEssentialMat(a, b, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, 1.0 / kF, mask);
      REQUIRE(Ecv.rows == 3);
      cv::Mat Rcv, tcv;
      cv::recoverPose(Ecv.rowRange(0, 3), a, b, cv::Mat::eye(3, 3, CV_64F), Rcv, tcv, mask);
      Eigen::Matrix3d R;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R(i, j) = Rcv.at<double>(i, j);
      ours_r.push_back(kestrel::test::rotation_angle_deg(r.R, s.R));
      cv_r.push_back(kestrel::test::rotation_angle_deg(R, s.R));
    }
  }
  std::printf("oracle: H clean-point RMS median ours %.3f px, calib3d %.3f px\n", median(ours_h) * kF,
              median(cv_h) * kF);
  std::printf("oracle: rotation error median ours %.4f deg, calib3d %.4f deg\n", median(ours_r), median(cv_r));
  REQUIRE(median(ours_h) <= median(cv_h));
  REQUIRE(median(ours_r) <= median(cv_r));
}
#endif

TEST_CASE("degenerate inputs give defined statuses and never NaN", "[geometry]") {
  const auto s = kestrel::test::make_two_view(e_scene(), 5);
  std::vector<Eigen::Vector2d> prev = s.prev(), cur = s.cur();
  HomographyResult h;
  EssentialResult e;
  auto clean = [&] {
    REQUIRE(h.H.allFinite());
    REQUIRE(e.E.allFinite());
    REQUIRE(e.R.allFinite());
    REQUIRE(e.t.allFinite());
  };
  SECTION("too few / mismatched") {
    std::span<const Eigen::Vector2d> p3(prev.data(), 3), c3(cur.data(), 3), c4(cur.data(), 4);
    REQUIRE(estimate_homography(p3, c3, h_params(), h) == GeometryStatus::kTooFewPoints);
    REQUIRE(estimate_homography(p3, c4, h_params(), h) == GeometryStatus::kTooFewPoints);
    std::span<const Eigen::Vector2d> p4(prev.data(), 4);
    REQUIRE(estimate_essential(p4, c4, e_params(), e) == GeometryStatus::kTooFewPoints);
    REQUIRE(estimate_homography({}, {}, h_params(), h) == GeometryStatus::kTooFewPoints);
    REQUIRE(estimate_essential({}, {}, e_params(), e) == GeometryStatus::kTooFewPoints);
    clean();
  }
  SECTION("too many") {
    std::vector<Eigen::Vector2d> big(kMaxCorrespondences + 1, Eigen::Vector2d(0.1, 0.2));
    REQUIRE(estimate_homography(big, big, h_params(), h) == GeometryStatus::kTooManyPoints);
    REQUIRE(estimate_essential(big, big, e_params(), e) == GeometryStatus::kTooManyPoints);
    clean();
  }
  SECTION("NaN and inf") {
    prev[17].x() = std::numeric_limits<double>::quiet_NaN();
    REQUIRE(estimate_homography(prev, cur, h_params(), h) == GeometryStatus::kNonFinite);
    REQUIRE(estimate_essential(prev, cur, e_params(), e) == GeometryStatus::kNonFinite);
    prev[17].x() = 0.1;
    cur[3].y() = std::numeric_limits<double>::infinity();
    REQUIRE(estimate_homography(prev, cur, h_params(), h) == GeometryStatus::kNonFinite);
    REQUIRE(estimate_essential(prev, cur, e_params(), e) == GeometryStatus::kNonFinite);
    clean();
    REQUIRE(h.num_inliers == 0);
  }
  SECTION("invalid parameters") {
    RansacParams p = h_params();
    p.threshold = 0;
    REQUIRE(estimate_homography(prev, cur, p, h) == GeometryStatus::kInvalidParams);
    p = h_params();
    p.confidence = 1.0;
    REQUIRE(estimate_essential(prev, cur, p, e) == GeometryStatus::kInvalidParams);
    p = h_params();
    p.max_iterations = 0;
    REQUIRE(estimate_homography(prev, cur, p, h) == GeometryStatus::kInvalidParams);
    p = h_params();
    p.threshold = std::numeric_limits<double>::quiet_NaN();
    REQUIRE(estimate_essential(prev, cur, p, e) == GeometryStatus::kInvalidParams);
    clean();
  }
  SECTION("all identical points") {
    std::vector<Eigen::Vector2d> same(100, Eigen::Vector2d(0.1, -0.05));
    REQUIRE(estimate_homography(same, same, h_params(), h) == GeometryStatus::kDegenerate);
    REQUIRE(estimate_essential(same, same, e_params(), e) == GeometryStatus::kDegenerate);
    clean();
    REQUIRE(h.H.isIdentity());
    REQUIRE(e.E.isZero());
  }
  SECTION("all collinear points") {
    std::vector<Eigen::Vector2d> a, b;
    for (int i = 0; i < 100; ++i) {
      a.emplace_back(-0.3 + 0.006 * i, 0.1 - 0.002 * i);
      b.emplace_back(-0.29 + 0.006 * i, 0.12 - 0.002 * i);
    }
    REQUIRE(estimate_homography(a, b, h_params(), h) == GeometryStatus::kDegenerate);
    const auto st = estimate_essential(a, b, e_params(), e);
    REQUIRE((st == GeometryStatus::kDegenerate || st == GeometryStatus::kOk || st == GeometryStatus::kNoConsensus));
    clean();
  }
  SECTION("all outliers") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.6, 0.6);
    std::vector<Eigen::Vector2d> a, b;
    for (int i = 0; i < 300; ++i) {
      a.emplace_back(u(rng), u(rng));
      b.emplace_back(u(rng), u(rng));
    }
    REQUIRE(estimate_homography(a, b, h_params(), h) == GeometryStatus::kNoConsensus);
    RansacParams p = e_params();
    p.threshold = 0.2 / kF;
    REQUIRE(estimate_essential(a, b, p, e) == GeometryStatus::kNoConsensus);
    clean();
    REQUIRE(h.num_inliers == 0);
    REQUIRE(e.num_inliers == 0);
  }
}

TEST_CASE("estimators are deterministic per seed", "[geometry]") {
  const auto s = kestrel::test::make_two_view(e_scene(), 11);
  const auto prev = s.prev(), cur = s.cur();
  HomographyResult h1, h2;
  EssentialResult e1, e2;
  estimate_homography(prev, cur, h_params(9), h1);
  estimate_homography(prev, cur, h_params(9), h2);
  estimate_essential(prev, cur, e_params(9), e1);
  estimate_essential(prev, cur, e_params(9), e2);
  REQUIRE(h1.H == h2.H);
  REQUIRE(h1.iterations == h2.iterations);
  REQUIRE(e1.E == e2.E);
  REQUIRE(e1.inlier == e2.inlier);
}

TEST_CASE("estimators make no heap allocation", "[geometry][alloc]") {
  const auto s = kestrel::test::make_two_view(e_scene(), 12);
  const auto prev = s.prev(), cur = s.cur();
  static HomographyResult h;
  static EssentialResult e;
  std::array<Eigen::Matrix3d, 10> Es;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  REQUIRE_NO_ALLOC(estimate_homography(prev, cur, h_params(), h); estimate_essential(prev, cur, e_params(), e);
                   essential_from_5(prev.data(), cur.data(), Es);
                   decompose_essential(e.E, prev, cur, nullptr, R, t));
  REQUIRE(h.status == GeometryStatus::kOk);
  REQUIRE(e.status == GeometryStatus::kOk);
  std::vector<Eigen::Vector2d> same(100, Eigen::Vector2d(0.1, -0.05));
  REQUIRE_NO_ALLOC(estimate_homography(same, same, h_params(), h); estimate_essential(same, same, e_params(), e));
}
