// Front-end tests on the synthetic aerial scene (moving camera over textured ground, moving
// textured targets): homography against the truth, measurements (feature clusters) at the
// targets' true positions, every degenerate input of the brief -> a defined
// status with no estimate, zero allocations after the first two frames.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/camera/camera_model.h"
#include "algo/frontend/frontend.h"
#include "tests/frontend/synthetic_scene.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using kestrel::test::SceneParams;
using kestrel::test::SyntheticScene;

namespace {

CameraModel scene_camera(const SyntheticScene& s) {
  CameraIntrinsics k;
  k.width = s.params().width;
  k.height = s.params().height;
  k.fx = k.fy = s.K()(0, 0);
  k.cx = s.K()(0, 2);
  k.cy = s.K()(1, 2);
  CameraModel cam;
  REQUIRE(cam.init(k) == CameraStatus::kOk);
  return cam;
}

// Largest transfer difference (pixels) between two normalized homographies over a grid.
double h_error_px(const Eigen::Matrix3d& Ha, const Eigen::Matrix3d& Hb, const Eigen::Matrix3d& K, int w, int h) {
  const Eigen::Matrix3d A = K * Ha * K.inverse(), B = K * Hb * K.inverse();
  double worst = 0;
  for (int y = 20; y < h; y += 40)
    for (int x = 20; x < w; x += 40) {
      const Eigen::Vector2d p(x, y);
      worst = std::max(worst, (SyntheticScene::apply(A, p) - SyntheticScene::apply(B, p)).norm());
    }
  return worst;
}

bool all_finite(const FrameMotion& m, const MeasurementScan& s) {
  if (!m.H.allFinite()) return false;
  for (const auto& z : s.z)
    if (!z.pos.allFinite() || !z.vel.allFinite() || !z.cov.allFinite()) return false;
  return true;
}

struct SeqResult {
  int frames = 0, ok = 0;
  double worst_h_px = 0;
  std::vector<int> hits;       // per target: frames with a measurement on it
  std::vector<int> visible;    // per target: frames (after the first) with it fully in view
  int visible_frames = 0;
  int false_meas = 0, total_meas = 0;
  double worst_pos_err_px = 0;
  std::vector<double> pos_err_px;
  double worst_vel_err = 0;    // relative
};

SeqResult run_sequence(SyntheticScene& scene, FrontendParams fp, int frames, bool check_vel) {
  const CameraModel cam = scene_camera(scene);
  auto fe_ptr = std::make_unique<Frontend>();
  Frontend& fe = *fe_ptr;
  REQUIRE(fe.init(fp, cam) == FrontendStatus::kOk);
  SeqResult r;
  r.hits.assign(scene.targets().size(), 0);
  r.visible.assign(scene.targets().size(), 0);
  cv::Mat img;
  const std::int64_t dt = 33'333'333;
  const double f = scene.focal();
  for (int k = 0; k < frames; ++k) {
    scene.render(k, img);
    FrameMotion m;
    MeasurementScan s;
    const FrontendStatus st = fe.process(img, 1'000'000'000 + k * dt, FrontendContext{}, m, s);
    REQUIRE(all_finite(m, s));
    if (k == 0) {
      CHECK(st == FrontendStatus::kFirstFrame);
      continue;
    }
    ++r.frames;
    if (st != FrontendStatus::kOk) {
      UNSCOPED_INFO("frame " << k << ": " << to_string(st));
      continue;
    }
    ++r.ok;
    REQUIRE(m.valid);
    REQUIRE(m.dt_ns == dt);
    r.worst_h_px = std::max(r.worst_h_px, h_error_px(m.H, scene.H_norm(k), scene.K(), img.cols, img.rows));
    ++r.visible_frames;
    for (std::size_t i = 0; i < scene.targets().size(); ++i) {
      bool in_view = true;
      for (const auto& q : scene.target_corners(static_cast<int>(i), k))
        in_view = in_view && q.x() > 10 && q.y() > 10 && q.x() < img.cols - 10 && q.y() < img.rows - 10;
      if (!in_view) continue;
      ++r.visible[i];
      const Eigen::Vector2d c = scene.target_center_px(static_cast<int>(i), k);
      const Eigen::Vector2d cn((c.x() - scene.K()(0, 2)) / f, (c.y() - scene.K()(1, 2)) / f);
      double best = 1e9;
      const Measurement* bm = nullptr;
      for (const auto& z : s.z) {
        const double d = (z.pos.cast<double>() - cn).norm() * f;
        if (d < best) {
          best = d;
          bm = &z;
        }
      }
      if (best < 15.0) {
        ++r.hits[i];
        r.worst_pos_err_px = std::max(r.worst_pos_err_px, best);
        r.pos_err_px.push_back(best);
        if (check_vel && bm) {
          // True apparent velocity of the target centre, homography-compensated.
          const Eigen::Vector2d c0 = scene.target_center_px(static_cast<int>(i), k - 1);
          const Eigen::Vector2d pred = SyntheticScene::apply(scene.H_px(k), c0);
          const Eigen::Vector2d v_true = (c - pred) / f / 0.033333333;
          const double rel = (bm->vel.cast<double>() - v_true).norm() / std::max(1e-6, v_true.norm());
          r.worst_vel_err = std::max(r.worst_vel_err, rel);
        }
      }
    }
    for (const auto& z : s.z) {
      ++r.total_meas;
      const Eigen::Vector2d px(z.pos.x() * f + scene.K()(0, 2), z.pos.y() * f + scene.K()(1, 2));
      if (scene.target_at(k, px, -12.0) < 0) ++r.false_meas;
    }
  }
  return r;
}

}  // namespace

TEST_CASE("Frontend: homography and target measurements on a synthetic flight", "[frontend]") {
  SceneParams sp;
  sp.seed = 5;
  SyntheticScene scene(sp);
  FrontendParams fp;
  const int frames = 30;
  const SeqResult r = run_sequence(scene, fp, frames, true);
  std::vector<double> e = r.pos_err_px;
  std::sort(e.begin(), e.end());
  const double med = e.empty() ? 1e9 : e[e.size() / 2];
  INFO("ok " << r.ok << "/" << r.frames << ", worst H error " << r.worst_h_px << " px, hits " << r.hits[0] << "/"
             << r.visible[0] << ", " << r.hits[1] << "/" << r.visible[1] << ", false " << r.false_meas << "/" << r.total_meas
             << ", median pos err " << med << " px, worst rel vel err " << r.worst_vel_err);
  CHECK(r.ok >= r.frames - 1);
  CHECK(r.worst_h_px < 0.5);
  for (std::size_t i = 0; i < r.hits.size(); ++i) {
    CHECK(r.visible[i] >= 20);
    CHECK(r.hits[i] >= static_cast<int>(0.85 * r.visible[i]));
  }
  CHECK(r.false_meas <= r.total_meas / 10);
  CHECK(med < 5.0);
  CHECK(r.worst_vel_err < 0.5);
}

namespace {

// Frame whose vertical strips move by different shifts (no single plane explains them).
cv::Mat shifted_strips(const cv::Mat& tex, int w, int h, int strips, const std::vector<cv::Point2d>& shifts) {
  cv::Mat out(h, w, CV_8UC1);
  for (int s = 0; s < strips; ++s) {
    const int x0 = s * w / strips, x1 = (s + 1) * w / strips;
    cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 100 - shifts[static_cast<std::size_t>(s)].x, 0, 1, 100 - shifts[static_cast<std::size_t>(s)].y);
    cv::Mat full;
    cv::warpAffine(tex, full, M, cv::Size(w, h), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
    full(cv::Rect(x0, 0, x1 - x0, h)).copyTo(out(cv::Rect(x0, 0, x1 - x0, h)));
  }
  return out;
}

struct Rig {
  CameraModel cam;
  std::unique_ptr<Frontend> fe = std::make_unique<Frontend>();
  FrameMotion m;
  MeasurementScan s;
  explicit Rig(const FrontendParams& fp = FrontendParams{}) {
    REQUIRE(cam.init(intrinsics_from_hfov(640, 480, 65.0)) == CameraStatus::kOk);
    REQUIRE(fe->init(fp, cam) == FrontendStatus::kOk);
  }
  FrontendStatus run(const cv::Mat& img, std::int64_t t, const FrontendContext& ctx = FrontendContext{}) {
    m.valid = true;  // must be cleared on failure
    s.z.clear();
    (void)s.z.push_back(Measurement{});
    return fe->process(img, t, ctx, m, s);
  }
  bool no_estimate() const { return !m.valid && s.z.empty() && m.H.allFinite() && m.H.isIdentity(); }
};

}  // namespace

TEST_CASE("Frontend: degenerate input gives a defined status and no estimate", "[frontend]") {
  const cv::Mat tex = kestrel::test::make_texture(900, 700, 31);
  const cv::Mat f0 = shifted_strips(tex, 640, 480, 1, {{0, 0}});
  const cv::Mat f1 = shifted_strips(tex, 640, 480, 1, {{3.2, 1.1}});
  const std::int64_t T = 1'000'000'000, dt = 33'000'000;

  SECTION("not initialized / invalid params") {
    auto fe = std::make_unique<Frontend>();
    FrameMotion m;
    MeasurementScan s;
    CHECK(fe->process(f0, T, FrontendContext{}, m, s) == FrontendStatus::kNotInitialized);
    CHECK(!m.valid);
    CameraModel cam;
    CHECK(fe->init(FrontendParams{}, cam) == FrontendStatus::kInvalidParams);  // invalid camera
    REQUIRE(cam.init(intrinsics_from_hfov(640, 480, 65.0)) == CameraStatus::kOk);
    FrontendParams bad;
    bad.eta1_sigmas = std::nan("");
    CHECK(fe->init(bad, cam) == FrontendStatus::kInvalidParams);
    bad = FrontendParams{};
    bad.features.lk_window = 4;
    CHECK(fe->init(bad, cam) == FrontendStatus::kInvalidParams);
  }
  SECTION("wrong image size / type / empty, then recovery") {
    Rig r;
    CHECK(r.run(f0, T) == FrontendStatus::kFirstFrame);
    CHECK(r.no_estimate());
    CHECK(r.run(cv::Mat(), T + dt) == FrontendStatus::kBadImage);
    CHECK(r.no_estimate());
    CHECK(r.run(cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)), T + dt) == FrontendStatus::kBadImage);
    CHECK(r.no_estimate());
    CHECK(r.run(cv::Mat(360, 640, CV_8UC1, cv::Scalar(1)), T + dt) == FrontendStatus::kBadImage);
    CHECK(r.no_estimate());
    CHECK(r.run(cv::Mat(480, 640, CV_16UC1, cv::Scalar(1)), T + dt) == FrontendStatus::kBadImage);
    CHECK(r.no_estimate());
    // The state was untouched: the next good frame is tracked against f0.
    CHECK(r.run(f1, T + dt) == FrontendStatus::kOk);
    CHECK(r.m.valid);
    CHECK(r.m.dt_ns == dt);
  }
  SECTION("dt <= 0") {
    Rig r;
    CHECK(r.run(f0, T) == FrontendStatus::kFirstFrame);
    CHECK(r.run(f1, T) == FrontendStatus::kBadTime);
    CHECK(r.no_estimate());
    CHECK(r.run(f1, T - dt) == FrontendStatus::kBadTime);
    CHECK(r.no_estimate());
    CHECK(r.run(f1, T + dt) == FrontendStatus::kOk);
  }
  SECTION("uniform image: too few features") {
    Rig r;
    const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(117));
    CHECK(r.run(flat, T) == FrontendStatus::kFirstFrame);
    CHECK(r.run(flat, T + dt) == FrontendStatus::kTooFewFeatures);
    CHECK(r.no_estimate());
    CHECK(r.run(f0, T + 2 * dt) == FrontendStatus::kTooFewFeatures);  // nothing to track yet
    CHECK(r.run(flat, T + 3 * dt) == FrontendStatus::kTooFewFeatures);  // every feature lost
    CHECK(r.no_estimate());
  }
  SECTION("every feature moving") {
    FrontendParams fp;
    fp.min_inlier_fraction = 0.1;
    Rig r(fp);
    CHECK(r.run(f0, T) == FrontendStatus::kFirstFrame);
    // Eight strips with unrelated shifts: the best plane explains about one or two of them.
    const cv::Mat g = shifted_strips(tex, 640, 480, 8, {{8, 0}, {-6, 5}, {2, -8}, {7, 7}, {-8, -3}, {0, 8}, {-5, -7}, {6, -4}});
    CHECK(r.run(g, T + dt) == FrontendStatus::kAllMoving);
    CHECK(r.no_estimate());
  }
  SECTION("homography fails: independent motion everywhere") {
    // A homography can still fit the few strips whose shifts happen to vary linearly with x
    // (measured: up to ~25 % of the features, which then ends as kAllMoving); requiring half
    // of the correspondences as inliers makes this scene a homography failure whatever the
    // draw of shifts.
    FrontendParams fp;
    fp.min_inlier_fraction = 0.5;
    Rig r(fp);
    CHECK(r.run(f0, T) == FrontendStatus::kFirstFrame);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-7, 7);
    std::vector<cv::Point2d> sh;
    for (int i = 0; i < 16; ++i) sh.emplace_back(u(rng), u(rng));
    const cv::Mat g = shifted_strips(tex, 640, 480, 16, sh);
    const FrontendStatus st = r.run(g, T + dt);
    CHECK(st == FrontendStatus::kHomographyFailed);
    CHECK(r.no_estimate());
  }
  SECTION("essential fails") {
    FrontendParams fp;
    fp.essential_threshold_px = 1e-7;
    Rig r(fp);
    CHECK(r.run(f0, T) == FrontendStatus::kFirstFrame);
    CHECK(r.run(f1, T + dt) == FrontendStatus::kEssentialFailed);
    CHECK(r.no_estimate());
    // Not required: the frame still yields H (classification from H and the context).
    fp.require_essential = false;
    Rig r2(fp);
    CHECK(r2.run(f0, T) == FrontendStatus::kFirstFrame);
    CHECK(r2.run(f1, T + dt) == FrontendStatus::kOk);
    CHECK(r2.m.valid);
  }
  SECTION("NaN / inf in the context is ignored, never propagated") {
    Rig r;
    FrontendContext ctx;
    ctx.attitude.valid = true;
    ctx.attitude.q_nb.coeffs() << std::nanf(""), 0, 0, 1;
    ctx.height.valid = true;
    ctx.height.height_m = std::numeric_limits<float>::infinity();
    ctx.velocity_valid = true;
    ctx.velocity_ned_mps << std::nanf(""), 1, 2;
    CHECK(r.run(f0, T, ctx) == FrontendStatus::kFirstFrame);
    CHECK(r.run(f1, T + dt, ctx) == FrontendStatus::kOk);
    CHECK(r.m.valid);
    CHECK(r.m.H.allFinite());
    for (const auto& z : r.s.z) CHECK((z.pos.allFinite() && z.vel.allFinite() && z.cov.allFinite()));
    // A valid attitude pair with a non-unit quaternion is ignored as well.
    ctx.attitude.q_nb.coeffs() << 0, 0, 0, 3;
    CHECK(r.run(f0, T + 2 * dt, ctx) == FrontendStatus::kOk);
  }
}

TEST_CASE("Frontend: zero allocations after the first two frames", "[frontend][alloc]") {
  SceneParams sp;
  sp.seed = 9;
  SyntheticScene scene(sp);
  std::vector<cv::Mat> frames(10);
  for (int k = 0; k < 10; ++k) scene.render(k, frames[static_cast<std::size_t>(k)]);
  const CameraModel cam = scene_camera(scene);
  FrontendParams fp;
  auto fe = std::make_unique<Frontend>();
  auto dbg = std::make_unique<FrontendDebug>();
  REQUIRE(fe->init(fp, cam) == FrontendStatus::kOk);
  FrameMotion m;
  MeasurementScan s;
  FrontendContext ctx;
  ctx.attitude.valid = true;
  ctx.height.valid = true;
  ctx.height.height_m = 40.f;
  REQUIRE(fe->process(frames[0], 0, ctx, m, s, dbg.get()) == FrontendStatus::kFirstFrame);
  REQUIRE(fe->process(frames[1], 33'000'000, ctx, m, s, dbg.get()) == FrontendStatus::kOk);
  int ok = 0;
  std::size_t meas = 0;
  REQUIRE_NO_ALLOC({
    for (int k = 2; k < 10; ++k) {
      if (fe->process(frames[static_cast<std::size_t>(k)], k * 33'000'000LL, ctx, m, s, dbg.get()) == FrontendStatus::kOk) ++ok;
      meas += s.z.size();
    }
    // Degenerate paths are allocation-free too.
    (void)fe->process(cv::Mat(), 11 * 33'000'000LL, ctx, m, s, dbg.get());
    (void)fe->process(frames[9], 0, ctx, m, s, dbg.get());
  });
  CHECK(ok == 8);
  CHECK(meas >= 8);
}
