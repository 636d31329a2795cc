// Issue 4, test E: moving camera. Frames k-1 and k of a camera looking 45 deg down at a ground
// plane 10-40 m below are related by the plane-induced homography H = R + t n' / d (normalized
// coordinates, K = I). Checks Theorem 1 (eqs. 10-12, algo/mtt/frame_transform.h):
//  - position: g(eps, H) equals H applied to the homogeneous point, and equals the projection in
//    frame k of the 3-D ground point seen at eps in frame k-1 (physical check of H itself);
//  - velocity and [p v] covariance: the first-order transform (Jacobian G, plus D(v) in
//    transform_state) matches a Monte-Carlo estimate: N states drawn from N(x, P), each mapped
//    through the TRUE mapping (p' = H.p dehomogenized, v' = d/dt of it by central difference,
//    independent of jacobian_G), sample covariance compared in the whitened metric
//    max |eig(C_mc^-1/2 C_code C_mc^-1/2) - 1| <= 10 % (every direction within 10 %).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "algo/mtt/frame_transform.h"
#include "algo/mtt/measurement_window.h"

using namespace kestrel::algo::mtt;

namespace {

Eigen::Vector2d apply_h(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.head<2>() / q.z();
}

struct CameraMotion {
  Eigen::Matrix3d H;      // H_{k-1}^k, H(2,2) = 1
  Eigen::Matrix3d R;      // X_k = R X_{k-1} + t
  Eigen::Vector3d t;
  Eigen::Vector3d n;      // ground normal in frame k-1 (n' X = d on the plane)
  double d = 0;           // height along the normal
};

// Camera 45 deg down (x right, y down, z forward) at height h; small inter-frame rotation
// (roll/pitch/yaw in rad) and translation (m, frame k-1 axes).
CameraMotion make_motion(double h, const Eigen::Vector3d& rpy, const Eigen::Vector3d& t) {
  CameraMotion m;
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  m.n = Eigen::Vector3d(0, c, s);  // world "down" in the tilted camera frame
  m.d = h;
  m.R = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  m.t = t;
  m.H = m.R + m.t * m.n.transpose() / m.d;
  m.H /= m.H(2, 2);
  return m;
}

// Random realistic inter-frame motion (30 Hz: up to ~2 deg per axis, up to 0.5 m).
CameraMotion random_motion(std::mt19937& rng) {
  std::uniform_real_distribution<double> h(10.0, 40.0), ang(-0.035, 0.035), tr(-0.5, 0.5);
  return make_motion(h(rng), {ang(rng), ang(rng), ang(rng)}, {tr(rng), tr(rng), tr(rng)});
}

// max |eig(A^-1/2 B A^-1/2) - 1| for SPD A (reference) and symmetric B.
double whitened_error(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  const Eigen::MatrixXd L = llt.matrixL();
  const Eigen::MatrixXd Li = L.inverse();
  const Eigen::MatrixXd M = Li * B * Li.transpose();
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (M + M.transpose())).eigenvalues();
  return std::max(std::abs(ev.minCoeff() - 1.0), std::abs(ev.maxCoeff() - 1.0));
}

struct McResult {
  Eigen::Vector4d mean;
  Eigen::Matrix4d cov;
};

// Draws n states [p v] ~ N(x, P), maps each through the true mapping, returns sample mean/cov.
McResult monte_carlo(const Eigen::Matrix3d& H, const Eigen::Vector4d& x, const Eigen::Matrix4d& P, int n, std::mt19937& rng) {
  const Eigen::Matrix4d L = Eigen::LLT<Eigen::Matrix4d>(P).matrixL();
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  Eigen::Matrix4d sum2 = Eigen::Matrix4d::Zero();
  std::vector<Eigen::Vector4d> ys(static_cast<std::size_t>(n));
  const double dt = 1e-4;  // central difference step (s): O(dt^2) error, negligible
  for (int i = 0; i < n; ++i) {
    Eigen::Vector4d w;
    for (int k = 0; k < 4; ++k) w(k) = nd(rng);
    const Eigen::Vector4d s = x + L * w;
    const Eigen::Vector2d p = s.head<2>(), v = s.tail<2>();
    Eigen::Vector4d y;
    y.head<2>() = apply_h(H, p);
    y.tail<2>() = (apply_h(H, p + v * dt) - apply_h(H, p - v * dt)) / (2 * dt);
    ys[static_cast<std::size_t>(i)] = y;
    sum += y;
  }
  McResult r;
  r.mean = sum / n;
  for (const auto& y : ys) sum2 += (y - r.mean) * (y - r.mean).transpose();
  r.cov = sum2 / (n - 1);
  return r;
}

}  // namespace

TEST_CASE("E: g(eps, H) is H applied to the point and the projection of the ground point", "[mtt][transform]") {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> ux(-1.0, 1.0), uy(-0.75, 0.75);
  double max_err_h = 0, max_err_3d = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const CameraMotion m = random_motion(rng);
    REQUIRE(homography_usable(m.H));
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector2d eps(ux(rng), uy(rng));
      Eigen::Vector2d out;
      REQUIRE(transform_point(m.H, eps, out));
      max_err_h = std::max(max_err_h, (out - apply_h(m.H, eps)).norm());
      // Ground point seen at eps in frame k-1: X = lambda (eps, 1), n' X = d.
      const Eigen::Vector3d ray = eps.homogeneous();
      const Eigen::Vector3d X = ray * (m.d / m.n.dot(ray));
      const Eigen::Vector3d Xk = m.R * X + m.t;
      REQUIRE(Xk.z() > 0);
      max_err_3d = std::max(max_err_3d, (out - Xk.head<2>() / Xk.z()).norm());
    }
  }
  std::printf("E position: max |g - H.eps| %.3g, max |g - projection| %.3g\n", max_err_h, max_err_3d);
  CHECK(max_err_h < 1e-12);
  CHECK(max_err_3d < 1e-9);
}

TEST_CASE("E: a point behind the camera is refused, out untouched", "[mtt][transform]") {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(2, 0) = 1.0;  // depth h3' eps + h4 = x + 1
  Eigen::Vector2d out(7, 7);
  CHECK_FALSE(transform_point(H, Eigen::Vector2d(-1.5, 0), out));
  CHECK(out == Eigen::Vector2d(7, 7));
  CHECK(transform_point(H, Eigen::Vector2d(1.0, 0.5), out));
  CHECK(out.isApprox(Eigen::Vector2d(0.5, 0.25)));
  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(0, 1) = std::nan("");
  CHECK_FALSE(homography_usable(bad));
  CHECK_FALSE(homography_usable(Eigen::Matrix3d::Zero()));
}

TEST_CASE("E: transformed velocity and [p v] covariance match Monte-Carlo within 10 %", "[mtt][transform]") {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> ux(-0.8, 0.8), uy(-0.6, 0.6), uv(-0.3, 0.3), ur(-0.6, 0.6);
  const int kSamples = 100000;
  double worst_full = 0, worst_t1_pp = 0, worst_t1_vv = 0, worst_vel = 0, worst_identity = 0;
  for (int trial = 0; trial < 30; ++trial) {
    // Realistic motion plus some larger ones (fast yaw/roll of 5 deg, 2 m) so that the transform
    // is far from the identity and a missing or wrong Jacobian would show.
    CameraMotion m = random_motion(rng);
    if (trial % 3 == 0) {
      std::uniform_real_distribution<double> big(-0.09, 0.09), bt(-2.0, 2.0), h(10.0, 40.0);
      m = make_motion(h(rng), {big(rng), big(rng), big(rng)}, {bt(rng), bt(rng), bt(rng)});
    }
    // A track state: position, velocity (normalized units/s), and a correlated covariance with
    // position sigma ~ 5e-3 and velocity sigma ~ 0.05.
    Eigen::Vector4d x(ux(rng), uy(rng), uv(rng), uv(rng));
    Eigen::Matrix4d A;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) A(i, j) = ur(rng);
    const Eigen::Vector4d sig(5e-3, 5e-3, 0.05, 0.05);
    Eigen::Matrix4d P = sig.asDiagonal() * (A * A.transpose() + 0.2 * Eigen::Matrix4d::Identity()) * sig.asDiagonal();
    P = 0.5 * (P + P.transpose());

    const McResult mc = monte_carlo(m.H, x, P, kSamples, rng);

    // Full first-order transform (G and D(v)).
    Vec6 xs = Vec6::Zero();
    xs.head<4>() = x;
    Mat6 Ps = Mat6::Zero();
    Ps.topLeftCorner<4, 4>() = P;
    REQUIRE(transform_state(m.H, xs, Ps));
    CHECK(xs.tail<2>().isZero(0));  // CV: acceleration stays exactly zero
    CHECK(Ps.bottomRows<2>().isZero(0));
    const Eigen::Matrix4d Pc = Ps.topLeftCorner<4, 4>();
    const double e_full = whitened_error(mc.cov, Pc);
    // Mean velocity against the MC mean, relative to the velocity spread.
    const Eigen::Matrix2d Cv = mc.cov.bottomRightCorner<2, 2>();
    const Eigen::Vector2d dv = xs.segment<2>(2) - mc.mean.tail<2>();
    const double e_vel = std::sqrt(dv.dot(Cv.ldlt().solve(dv)));
    // Theorem 1 as printed: position and velocity blocks through G.
    Vec2 p = x.head<2>(), v = x.tail<2>();
    Mat2 Pp = P.topLeftCorner<2, 2>(), Pv = P.bottomRightCorner<2, 2>();
    REQUIRE(transform_state_theorem1(m.H, p, v, Pp, Pv));
    CHECK((p - xs.head<2>()).norm() < 1e-12);
    CHECK((v - xs.segment<2>(2)).norm() < 1e-12);
    const double e_pp = whitened_error(mc.cov.topLeftCorner<2, 2>(), Pp);
    const double e_vv = whitened_error(mc.cov.bottomRightCorner<2, 2>(), Pv);
    // Sensitivity: the untransformed covariance, for scale.
    const double e_id = whitened_error(mc.cov, P);
    worst_full = std::max(worst_full, e_full);
    worst_t1_pp = std::max(worst_t1_pp, e_pp);
    worst_t1_vv = std::max(worst_t1_vv, e_vv);
    worst_vel = std::max(worst_vel, e_vel);
    if (trial % 3 == 0) worst_identity = std::max(worst_identity, e_id);
    INFO("trial " << trial << ": full " << e_full << " thm1 pp " << e_pp << " vv " << e_vv << " identity " << e_id);
    CHECK(e_full <= 0.10);
    CHECK(e_pp <= 0.10);
    CHECK(e_vv <= 0.10);
    CHECK(e_vel <= 0.05);  // mean velocity within 5 % of its own standard deviation
  }
  std::printf("E covariance vs Monte-Carlo (%d samples, 30 motions): full [p v] max whitened error %.2f %%, "
              "Theorem 1 pp %.2f %%, vv %.2f %%, mean velocity %.3f sigma; untransformed P (large motions) %.1f %%\n",
              kSamples, 100 * worst_full, 100 * worst_t1_pp, 100 * worst_t1_vv, worst_vel, 100 * worst_identity);
  // The metric discriminates: ignoring the transform is far outside the tolerance.
  CHECK(worst_identity > 0.3);
}

TEST_CASE("E: measurement covariance through G matches Monte-Carlo; window moves measurements", "[mtt][transform]") {
  std::mt19937 rng(77);
  const CameraMotion m = make_motion(15.0, {0.02, -0.03, 0.06}, {0.4, -0.3, 0.8});
  Eigen::Vector2d pos(0.3, -0.2);
  Eigen::Matrix2d cov;
  cov << 4e-5, 1.5e-5, 1.5e-5, 2e-5;
  // MC of the position only.
  const Eigen::Matrix2d L = Eigen::LLT<Eigen::Matrix2d>(cov).matrixL();
  std::normal_distribution<double> nd(0.0, 1.0);
  const int n = 100000;
  std::vector<Eigen::Vector2d> ys;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d y = apply_h(m.H, pos + L * Eigen::Vector2d(nd(rng), nd(rng)));
    ys.push_back(y);
    mean += y;
  }
  mean /= n;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& y : ys) C += (y - mean) * (y - mean).transpose();
  C /= (n - 1);
  Vec2 p = pos;
  Mat2 c = cov;
  REQUIRE(transform_measurement(m.H, p, c));
  const double e = whitened_error(C, c);
  std::printf("E measurement covariance vs Monte-Carlo: %.2f %%\n", 100 * e);
  CHECK(e <= 0.10);
  CHECK((p - apply_h(m.H, pos)).norm() < 1e-12);

  // The window applies the same transform to its free measurements (float storage) and leaves
  // used ones alone.
  auto w = std::make_unique<MeasurementWindow>(4);
  w->push_scan(1000);
  WindowScan& s = w->scan(0);
  REQUIRE(s.set(0, pos, cov));
  REQUIRE(s.set(1, pos, cov));
  s.n = 2;
  s.n_free = 2;
  s.mark_used(1);
  CHECK(w->transform(m.H) == 0);
  CHECK((w->scan(0).pos(0) - p).norm() < 1e-6);
  CHECK((w->scan(0).cov(0) - c).norm() < 1e-6 * c.norm() + 1e-9);
  CHECK((w->scan(0).pos(1) - pos).norm() < 1e-6);  // used: not moved
}

// Tracker level: a camera 45 deg down at 20 m, yawing +-11 deg at 0.48 Hz (up to 34 deg/s) and
// translating +-2 m sideways / forward (oscillating), 3 targets moving at constant velocity on the
// ground, clutter. (Checked by mutation: with the window/bank transform disabled in step() this
// test fails: MOTA 0.79-0.87, 7-9 ID switches per seed, NEES 4.4.)
// The image trajectories are far from constant velocity; with the transform the tracker keeps
// one ID per target and its reported position covariance is consistent with the actual error
// (NEES, 2 dof). The camera-induced image motion is checked to be large (not a static scene).
#include "tests/mtt/mtt_scene.h"

namespace {

Eigen::Matrix3d ground_camera(int k, double rate_hz) {
  const double t = k / rate_hz;
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  const Eigen::Vector3d n0(0, c, s);                 // ground normal, frame 0
  const Eigen::Vector3d side(1, 0, 0), fwd(0, -s, c);  // horizontal directions, frame 0
  const double d0 = 20.0;
  const double yaw = 0.2 * std::sin(3.0 * t);
  const Eigen::Vector3d centre = side * 2.0 * std::sin(2.0 * t) + fwd * 2.0 * std::sin(1.3 * t);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, n0).toRotationMatrix();
  Eigen::Matrix3d H = R * (Eigen::Matrix3d::Identity() - centre * n0.transpose() / d0);
  return H / H(2, 2);
}

struct CameraRun {
  kestrel::test::mtt::SceneResult r;
  double nees = 0;
  std::size_t nees_n = 0;
};

CameraRun run_camera(std::uint32_t seed) {
  using namespace kestrel::test::mtt;
  SceneConfig cfg;
  cfg.seed = seed;
  cfg.scans = 300;
  cfg.clutter = 10;
  cfg.camera = [](int k) { return ground_camera(k, 30.0); };
  const std::vector<Trajectory> tg = {constant_velocity({-0.3, -0.1}, {0.04, 0.01}),
                                      constant_velocity({0.25, 0.15}, {-0.03, 0.02}),
                                      constant_velocity({0.0, 0.25}, {0.02, -0.04})};
  CameraRun out;
  auto on_scan = [&](int, const TrackList& l, const std::vector<kestrel::test::MotPoint>& truth) {
    for (const auto& t : l.tracks) {
      if (!t.good) continue;
      for (const auto& g : truth) {
        const Eigen::Vector2d e(t.pos.x() - g.x, t.pos.y() - g.y);
        if (e.norm() > 0.03) continue;
        const Eigen::Matrix2d P = t.cov.topLeftCorner<2, 2>().cast<double>();
        out.nees += e.dot(P.ldlt().solve(e));
        ++out.nees_n;
      }
    }
  };
  out.r = run_scene(test_params(), cfg, tg, on_scan);
  return out;
}

}  // namespace

TEST_CASE("E: moving camera, tracker keeps IDs and a consistent covariance through the transform", "[mtt][transform]") {
  double nees_sum = 0, mota_min = 1;
  std::size_t n = 0, extra_ids = 0;
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    const CameraRun c = run_camera(seed);
    nees_sum += c.nees;
    n += c.nees_n;
    mota_min = std::min(mota_min, c.r.mot.mota);
    for (std::size_t h : c.r.hyps_per_object) extra_ids += h > 1 ? h - 1 : 0;
    std::printf("E camera seed %u: MOTA %.4f idsw %zu ids %zu fp %zu fn %zu\n", seed, c.r.mot.mota, c.r.mot.id_switches,
                c.r.ids_issued, c.r.mot.false_positives, c.r.mot.misses);
    CHECK(c.r.mot.id_switches == 0);
    CHECK(c.r.never_tracked == 0);
  }
  // Camera-induced motion of the image centre and corner over the run (max excursion).
  double excursion = 0;
  for (int k = 0; k < 300; ++k)
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.5, 0.4)})
      excursion = std::max(excursion, (apply_h(ground_camera(k, 30.0), p) - p).norm());
  CHECK(excursion > 0.1);
  const double nees = nees_sum / static_cast<double>(n);
  std::printf("E camera: image excursion %.3f, min MOTA %.4f, extra IDs %zu, mean position NEES %.2f (2 expected) over %zu "
              "matches\n", excursion, mota_min, extra_ids, nees, n);
  CHECK(mota_min >= 0.9);
  CHECK(extra_ids == 0);
  CHECK(nees < 4.0);
}
