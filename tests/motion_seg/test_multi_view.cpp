// Multi-view accumulation (MultiViewParallax) on a seeded image sequence: a camera flying
// forward, static ground and structure up to 15 m, and a SLOW target moving in the camera's
// direction (too little parallax excess to be flagged reliably in a single frame pair).
// Each point keeps its ID and one noisy observation per frame, as a feature tracker gives.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "algo/motion_seg/multi_view.h"
#include "tests/geometry/scene.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using kestrel::test::PointClass;

namespace {

constexpr double kF = 500.0;

struct WorldPoint {
  Eigen::Vector3d X0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  PointClass cls;
  std::uint32_t id;
};

struct SeqResult {
  long movers = 0, single = 0, multi = 0, structure = 0, structure_single = 0, structure_multi = 0;
  long ground = 0, ground_multi = 0;
};

void run_sequence(double height_m, double alpha, std::uint32_t seed, int frames, SeqResult& res,
                  const MultiViewParams& mvp = MultiViewParams{}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> noise(0, 0.5 / kF);
  const Eigen::Vector3d vcam(0, 10, 0);
  const double dt = 0.1;
  std::vector<kestrel::test::CameraPose> poses;
  auto pose0 = kestrel::test::make_pose(height_m, 0, M_PI / 4);
  for (int k = 0; k < frames; ++k) {
    auto p = pose0;
    p.C += vcam * dt * k;
    p.R_wc = pose0.R_wc * kestrel::test::random_rotation(rng, 0.3);
    poses.push_back(p);
  }
  // World points: rays through random pixels of the middle frame (visible most of the time).
  std::vector<WorldPoint> pts;
  const auto& mid = poses[frames / 2];
  auto ground_at = [&](double ex, double ey, Eigen::Vector3d& X) {
    const Eigen::Vector3d ray = mid.R_wc * Eigen::Vector3d(ex, ey, 1);
    if (ray.z() > -1e-3) return false;
    X = mid.C - mid.C.z() / ray.z() * ray;
    return true;
  };
  std::uint32_t next_id = 1;
  for (int i = 0; i < 600; ++i) {
    Eigen::Vector3d X;
    // One draw per statement, y before x (see random_rotation in tests/geometry/scene.h).
    const double ey = (2 * u01(rng) - 1) * 0.45;
    if (!ground_at((2 * u01(rng) - 1) * 0.6, ey, X)) continue;
    WorldPoint w;
    w.id = next_id++;
    if (i < 300) {
      w.cls = PointClass::kGround;
      w.X0 = X;
    } else if (i < 480) {
      w.cls = PointClass::kStructure;
      w.X0 = X + Eigen::Vector3d(0, 0, 0.5 + 14.5 * u01(rng));
    } else {
      w.cls = PointClass::kMover;
      w.X0 = X - vcam * alpha * dt * (frames / 2) + Eigen::Vector3d(0, 0, 1.5 * u01(rng));
      w.v = alpha * vcam;
    }
    pts.push_back(w);
  }
  // Observations: one noisy normalized point per (point, frame), or none if not visible.
  const std::size_t n = pts.size();
  std::vector<std::vector<Eigen::Vector2d>> obs(frames, std::vector<Eigen::Vector2d>(n));
  std::vector<std::vector<bool>> vis(frames, std::vector<bool>(n, false));
  for (int k = 0; k < frames; ++k)
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d Xc = poses[k].to_cam(pts[i].X0 + pts[i].v * dt * k);
      if (Xc.z() < 0.5) continue;
      const Eigen::Vector2d e = Xc.head<2>() / Xc.z();
      if (std::fabs(e.x()) > 0.64 || std::fabs(e.y()) > 0.48) continue;
      const double ny = noise(rng);
      obs[k][i] = e + Eigen::Vector2d(noise(rng), ny);
      vis[k][i] = true;
    }
  MultiViewParallax mv(mvp);
  static HomographyResult h;
  static EssentialResult e;
  MotionSegParams mp;
  mp.eta1 = 2.0 / kF;
  mp.eta2 = 1.5 / kF;
  mp.noise_sigma = 0.5 / kF;
  for (int k = 1; k < frames; ++k) {
    std::vector<Eigen::Vector2d> a, b;
    std::vector<std::uint32_t> ids;
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < n; ++i)
      if (vis[k - 1][i] && vis[k][i]) {
        a.push_back(obs[k - 1][i]);
        b.push_back(obs[k][i]);
        ids.push_back(pts[i].id);
        idx.push_back(i);
      }
    RansacParams hp;
    hp.threshold = 2.0 / kF;
    hp.seed = seed * 100 + k;
    RansacParams ep = hp;
    ep.threshold = 1.0 / kF;
    REQUIRE(estimate_homography(a, b, hp, h) == GeometryStatus::kOk);
    REQUIRE(estimate_essential(a, b, ep, e) == GeometryStatus::kOk);
    MotionContext ctx;
    ctx.height_m = height_m;
    ctx.height_valid = true;
    ctx.ground_normal_cam = poses[k - 1].R_wc.transpose() * Eigen::Vector3d(0, 0, -1);
    ctx.normal_valid = true;
    std::vector<MotionLabel> l(a.size());
    std::vector<ParallaxMeasurement> pm(a.size());
    REQUIRE(classify_motion(a, b, h, &e, mp, ctx, l, nullptr, pm) == MotionSegStatus::kOk);
    const std::vector<MotionLabel> single = l;
    MultiViewStats st;
    REQUIRE_NO_ALLOC(REQUIRE(mv.update(ids, pm, l, &st) == MotionSegStatus::kOk));
    if (k < frames - 3) continue;  // score the last frames (evidence had time to build)
    for (std::size_t j = 0; j < a.size(); ++j) {
      const auto cls = pts[idx[j]].cls;
      const bool s1 = single[j] == MotionLabel::kMoving, m1 = l[j] == MotionLabel::kMoving;
      if (cls == PointClass::kMover) {
        ++res.movers;
        res.single += s1;
        res.multi += m1;
      } else if (cls == PointClass::kStructure) {
        ++res.structure;
        res.structure_single += s1;
        res.structure_multi += m1;
      } else {
        ++res.ground;
        res.ground_multi += m1;
      }
    }
  }
}

struct Rates {
  double rec1, recm, struct1, structm, groundm, precm;
};
Rates rates(const SeqResult& r) {
  const double tp = static_cast<double>(r.multi), fp = static_cast<double>(r.structure_multi + r.ground_multi);
  return {double(r.single) / r.movers, double(r.multi) / r.movers, double(r.structure_single) / r.structure,
          double(r.structure_multi) / r.structure, double(r.ground_multi) / r.ground, tp + fp > 0 ? tp / (tp + fp) : 1.0};
}

}  // namespace

// A slow mover (0.2x the camera speed, same direction) at 30 m: its single-frame parallax
// excess is ~1-5 sigma (far points least), so one frame pair flags only ~30 % of its features.
// The accumulated test over the ~9 frame pairs of the sequence (10 frames at 10 Hz, scored on
// the last 3) reaches a recall of ~0.79 at the default 3-sigma threshold: with independent
// frame-pair noise (KLT drift) the evidence grows as sqrt(frames), and the far features need
// ~15-20 pairs to pass 3 sigma. Issue 9's 0.9 is asked at half and equal speed (next test,
// reached); for 0.2x it is NOT reached in 1 s of video: asserted at what is reached. Lowering the
// threshold would buy recall with false alarms of static points lying at a bound of the static
// interval (ground, tallest structure: about 0.6 % per check at 2.5 sigma, 0.13 % at 3).
TEST_CASE("multi-view: accumulated parallax evidence finds slow movers along the epipolar lines",
          "[motion_seg][multi_view]") {
  SeqResult r;
  for (std::uint32_t seed = 1; seed <= 4; ++seed) run_sequence(30.0, 0.2, seed, 10, r);
  const Rates q = rates(r);
  std::printf("multi-view (h 30 m, target at 0.2x the camera speed, same direction): mover recall single-frame "
              "%.3f, multi-view %.3f; structure->moving single %.3f, multi %.3f; ground->moving multi %.4f; "
              "precision multi %.3f [movers %ld structure %ld]\n",
              q.rec1, q.recm, q.struct1, q.structm, q.groundm, q.precm, r.movers, r.structure);
  INFO("multi-view recall " << q.recm << " (issue 9 asks 0.9 at half/equal speed; 0.2x is not reached in 10 frames)");
  REQUIRE(q.recm >= 0.75);
  REQUIRE(q.recm > q.rec1 + 0.3);
  REQUIRE(q.structm <= 0.05);
  REQUIRE(q.groundm <= 0.01);
}

// Issue 9's multi-view rows: camera translating along the target's direction, static
// structure up to 15 m, target at half and equal speed in the same direction, 1.5x, and
// against it at 2x and 1x. A target moving AGAINST the camera at speed ratio a has the image
// track of a static point at a / (1 + a) of the altitude (equal speed: half the altitude),
// in any number of views; while that height is within the tallest expected structure (15 m:
// against-equal at 10-30 m, against-2x at 10-20 m) it is fundamentally unobservable from the
// images alone, so those rows are printed, not asserted. Every other row is asserted.
TEST_CASE("multi-view: issue 9 rows (same direction at 0.5x / 1x / 1.5x, against at 2x and 1x)",
          "[motion_seg][multi_view]") {
  struct Row {
    double alpha;
    const char* name;
  };
  const Row rows[] = {{0.5, "same direction, half speed"},  {1.0, "same direction, equal speed"},
                      {1.5, "same direction, 1.5x speed"},   {-2.0, "against, 2x speed"},
                      {-1.0, "against, equal speed"}};
  for (const Row& row : rows) {
    for (double h : {10.0, 20.0, 30.0, 40.0}) {
      SeqResult r;
      for (std::uint32_t seed = 1; seed <= 2; ++seed) run_sequence(h, row.alpha, 100 + seed, 10, r);
      const Rates q = rates(r);
      // Against at speed ratio a: the same image track as a static point at a / (1 + a) of the
      // altitude; observable only when that is clearly above the tallest structure (15 m).
      const double a = -row.alpha;
      const bool asserted = a <= 0 || a / (1 + a) * h >= 1.25 * 15.0;
      std::printf("multi-view %-28s h %2.0f m: recall single %.3f multi %.3f, precision multi %.3f, structure->moving "
                  "%.3f, ground->moving %.4f%s\n",
                  row.name, h, q.rec1, q.recm, q.precm, q.structm, q.groundm, asserted ? "" : "  (unobservable: informational)");
      if (!asserted) continue;
      INFO(row.name << " at h " << h << " m");
      CHECK(q.recm >= 0.9);
      CHECK(q.precm >= 0.9);
      CHECK(q.structm <= 0.05);
    }
  }
}

TEST_CASE("multi-view: bad input and capacity", "[motion_seg][multi_view]") {
  MultiViewParallax mv;
  std::vector<std::uint32_t> ids(3, 1);
  std::vector<ParallaxMeasurement> pm(2);
  std::vector<MotionLabel> l(3, MotionLabel::kParallax);
  REQUIRE(mv.update(ids, pm, l) == MotionSegStatus::kSizeMismatch);
  MultiViewParallax bad(MultiViewParams{1.5, 4.0, 3, 30});
  pm.resize(3);
  REQUIRE(bad.update(ids, pm, l) == MotionSegStatus::kInvalidParams);
  // More IDs than slots: the overflow is counted, never UB; an ID with constant excess of
  // 5 sigma is flagged after min_frames.
  std::vector<std::uint32_t> many(kMaxMultiViewFeatures + 100);
  std::vector<ParallaxMeasurement> mp(many.size());
  std::vector<MotionLabel> ml(many.size(), MotionLabel::kParallax);
  for (std::size_t i = 0; i < many.size(); ++i) {
    many[i] = static_cast<std::uint32_t>(i * 7 + 3);
    mp[i].valid = true;
    mp[i].bounded = true;
    mp[i].lo_sigmas = i == 0 ? -2.5 : 1.0;  // ID 0 below the lower bound, the others inside
    mp[i].hi_sigmas = i == 0 ? -8.0 : -3.0;
  }
  MultiViewStats st;
  for (int k = 0; k < 4; ++k) {
    std::fill(ml.begin(), ml.end(), MotionLabel::kParallax);
    REQUIRE_NO_ALLOC(mv.update(many, mp, ml, &st));
  }
  REQUIRE(st.dropped >= 100);
  REQUIRE(st.tracked <= kMaxMultiViewFeatures);
  REQUIRE(ml[0] == MotionLabel::kMoving);  // 4 frames of -2.5 sigma: -L/sqrt(W) ~ 4.8 > 3
  REQUIRE(ml[1] == MotionLabel::kParallax);
  REQUIRE(mv.score(many[0]) > 4.0);
  mv.reset();
  REQUIRE(mv.score(many[0]) == 0.0);
}
