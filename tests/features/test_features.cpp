// Feature tracker tests: accuracy of pyramidal LK on known homographic warps, replenishment
// only where features are missing, stable never-reused IDs, rejection of bad input,
// allocation-free steady state.
#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/features/feature_tracker.h"
#include "tests/frontend/synthetic_scene.h"
#include "tests/support/alloc_guard.h"

using kestrel::algo::FeatureStatus;
using kestrel::algo::FeatureTracker;
using kestrel::algo::FeatureTrackerParams;

namespace {

cv::Mat warp(const cv::Mat& tex, const Eigen::Matrix3d& G, int w, int h) {
  cv::Mat gm(3, 3, CV_64F), out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) gm.at<double>(r, c) = G(r, c);
  cv::warpPerspective(tex, out, gm, cv::Size(w, h), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

Eigen::Matrix3d similarity(double tx, double ty, double deg, double scale, double cx, double cy) {
  const double a = deg * M_PI / 180.0;
  Eigen::Matrix3d T1, R, T2;
  T1 << 1, 0, -cx, 0, 1, -cy, 0, 0, 1;
  R << scale * std::cos(a), -scale * std::sin(a), 0, scale * std::sin(a), scale * std::cos(a), 0, 0, 0, 1;
  T2 << 1, 0, cx + tx, 0, 1, cy + ty, 0, 0, 1;
  return T2 * R * T1;
}

double median(std::vector<double> v) {
  if (v.empty()) return 1e9;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST_CASE("KLT: median error <= 0.1 px on homographic warps up to 20 px/frame", "[features]") {
  const int W = 640, H = 480;
  const cv::Mat tex = kestrel::test::make_texture(1200, 1000, 11);
  Eigen::Matrix3d G0;
  G0 << 1, 0, -250, 0, 1, -250, 0, 0, 1;  // texture -> frame 0
  struct Case {
    double tx, ty, deg, scale, persp;
  };
  const Case cases[] = {{3.3, -1.7, 0.3, 1.0, 0}, {8.4, 6.1, -0.8, 1.01, 0}, {-14.2, 9.7, 1.0, 0.99, 2e-6},
                        {19.6, -3.1, 0.5, 1.015, 0}, {-2.5, -19.8, -1.2, 1.0, -2e-6}};
  FeatureTrackerParams p;
  p.width = W;
  p.height = H;
  p.target_features = 500;
  for (const Case& c : cases) {
    Eigen::Matrix3d M = similarity(c.tx, c.ty, c.deg, c.scale, W / 2.0, H / 2.0);
    M(2, 0) = c.persp;
    const cv::Mat f0 = warp(tex, G0, W, H), f1 = warp(tex, M * G0, W, H);
    FeatureTracker t;
    REQUIRE(t.init(p) == FeatureStatus::kOk);
    REQUIRE(t.process(f0) == FeatureStatus::kOk);
    const std::size_t n0 = t.size();
    REQUIRE(n0 >= 400);
    REQUIRE(t.process(f1) == FeatureStatus::kOk);
    std::vector<double> err;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i].age == 0) continue;
      const Eigen::Vector2d truth = kestrel::test::SyntheticScene::apply(M, t[i].prev_px.cast<double>());
      err.push_back((truth - t[i].cur_px.cast<double>()).norm());
    }
    INFO("shift " << std::hypot(c.tx, c.ty) << " px: tracked " << err.size() << " of " << n0 << ", median " << median(err)
                  << ", lost " << t.stats().lost << " (fb " << t.stats().lost_fb << ")");
    CHECK(err.size() >= static_cast<std::size_t>(0.85 * n0));  // the rest left the image or failed FB
    CHECK(median(err) <= 0.1);
    // The forward-backward check leaves no gross errors.
    std::sort(err.begin(), err.end());
    CHECK(err[static_cast<std::size_t>(0.98 * err.size())] < 1.0);
  }
}

TEST_CASE("KLT: forward-backward gate: level-0 check where the flow is consistent, full check elsewhere", "[features]") {
  // Background under a similarity warp plus a small textured object moving another way (like the
  // followed car). With the gate, most background tracks are checked back on level 0 only; the
  // object's tracks disagree with their neighbours and get the full backward pass. The results
  // must match those of the full check (fb_gate_px = 0).
  const int W = 640, H = 480;
  const cv::Mat tex = kestrel::test::make_texture(1200, 1000, 31);
  const cv::Mat obj = kestrel::test::make_texture(56, 56, 32, 1.6);
  Eigen::Matrix3d G0;
  G0 << 1, 0, -250, 0, 1, -250, 0, 0, 1;
  const Eigen::Matrix3d M = similarity(6.2, -3.1, 0.4, 1.0, W / 2.0, H / 2.0);
  cv::Mat f0 = warp(tex, G0, W, H), f1 = warp(tex, M * G0, W, H);
  const cv::Rect o0(300, 200, 56, 56), o1(295, 207, 56, 56);  // object moves (-5, +7)
  obj.copyTo(f0(o0));
  obj.copyTo(f1(o1));
  struct Run {
    int tracked = 0, fb_short = 0, lost_fb = 0, on_object = 0;
    double bg_median = 1e9, bg_p98 = 1e9, obj_median = 1e9;
  };
  auto run = [&](float gate) {
    FeatureTrackerParams p;
    p.width = W;
    p.height = H;
    p.fb_gate_px = gate;
    FeatureTracker t;
    REQUIRE(t.init(p) == FeatureStatus::kOk);
    REQUIRE(t.process(f0) == FeatureStatus::kOk);
    REQUIRE(t.process(f1) == FeatureStatus::kOk);
    Run r;
    r.tracked = t.stats().tracked;
    r.fb_short = t.stats().fb_short;
    r.lost_fb = t.stats().lost_fb;
    std::vector<double> bg, ob;
    const cv::Rect inner(o0.x + 3, o0.y + 3, o0.width - 6, o0.height - 6), outer(o0.x - 12, o0.y - 12, o0.width + 24, o0.height + 24);
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i].age == 0) continue;
      const cv::Point pp(static_cast<int>(t[i].prev_px.x()), static_cast<int>(t[i].prev_px.y()));
      if (inner.contains(pp)) {
        ++r.on_object;
        ob.push_back((t[i].prev_px.cast<double>() + Eigen::Vector2d(-5, 7) - t[i].cur_px.cast<double>()).norm());
      } else if (!outer.contains(pp)) {
        bg.push_back((kestrel::test::SyntheticScene::apply(M, t[i].prev_px.cast<double>()) - t[i].cur_px.cast<double>()).norm());
      }
    }
    r.bg_median = median(bg);
    r.obj_median = median(ob);
    std::sort(bg.begin(), bg.end());
    if (!bg.empty()) r.bg_p98 = bg[static_cast<std::size_t>(0.98 * bg.size())];
    return r;
  };
  const Run full = run(0.f), gated = run(0.5f);
  INFO("full: tracked " << full.tracked << " lost_fb " << full.lost_fb << " object " << full.on_object << " bg median "
                        << full.bg_median << " p98 " << full.bg_p98 << " object median " << full.obj_median);
  INFO("gated: tracked " << gated.tracked << " level-0 checks " << gated.fb_short << " lost_fb " << gated.lost_fb << " object "
                         << gated.on_object << " bg median " << gated.bg_median << " p98 " << gated.bg_p98
                         << " object median " << gated.obj_median);
  CHECK(full.fb_short == 0);
  CHECK(gated.fb_short >= gated.tracked / 2);                         // most tracks take the short check
  CHECK(gated.tracked - gated.fb_short >= gated.on_object);           // room for the object's full checks
  CHECK(std::abs(gated.tracked - full.tracked) <= full.tracked / 50);  // same survivors within 2 %
  CHECK(full.on_object >= 4);
  CHECK(gated.on_object == full.on_object);
  CHECK(gated.obj_median <= 0.1);
  CHECK(gated.bg_median <= 0.1);
  CHECK(gated.bg_p98 < 1.0);
  CHECK(gated.bg_p98 <= full.bg_p98 + 0.05);
}

TEST_CASE("KLT: a rotation/homography prior seeds LK beyond its basin", "[features]") {
  const int W = 640, H = 480;
  const cv::Mat tex = kestrel::test::make_texture(1400, 1100, 12);
  Eigen::Matrix3d G0;
  G0 << 1, 0, -300, 0, 1, -300, 0, 0, 1;
  const Eigen::Matrix3d M = similarity(95.0, -60.0, 2.0, 1.0, W / 2.0, H / 2.0);  // ~112 px
  const cv::Mat f0 = warp(tex, G0, W, H), f1 = warp(tex, M * G0, W, H);
  FeatureTrackerParams p;
  p.width = W;
  p.height = H;
  p.pyramid_levels = 3;  // basin ~ 4 * 5 px: far too small for 112 px without a prior
  auto run = [&](const Eigen::Matrix3f* prior, double& med) {
    FeatureTracker t;
    REQUIRE(t.init(p) == FeatureStatus::kOk);
    t.process(f0);
    t.process(f1, prior);
    std::vector<double> err;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i].age > 0)
        err.push_back((kestrel::test::SyntheticScene::apply(M, t[i].prev_px.cast<double>()) - t[i].cur_px.cast<double>()).norm());
    med = median(err);
    return err.size();
  };
  double med_no = 0, med_prior = 0;
  const Eigen::Matrix3f Mf = M.cast<float>();
  const std::size_t n_no = run(nullptr, med_no);
  const std::size_t n_prior = run(&Mf, med_prior);
  INFO("no prior: " << n_no << " tracked; prior: " << n_prior << " tracked, median " << med_prior);
  CHECK(n_no < 50);
  CHECK(n_prior > 250);
  CHECK(med_prior < 0.1);
  // A bad prior is reported and ignored.
  FeatureTracker t;
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  t.process(f0);
  Eigen::Matrix3f bad = Eigen::Matrix3f::Identity();
  bad(0, 2) = std::nanf("");
  CHECK(t.process(f0, &bad) == FeatureStatus::kBadPrior);
  CHECK(t.stats().tracked > 300);
}

TEST_CASE("KLT: replenishment searches only cells that are missing features", "[features]") {
  const int W = 640, H = 480;
  const cv::Mat tex = kestrel::test::make_texture(900, 800, 21);
  Eigen::Matrix3d G0;
  G0 << 1, 0, -100, 0, 1, -100, 0, 0, 1;
  FeatureTrackerParams p;
  p.width = W;
  p.height = H;
  FeatureTracker t;
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  const cv::Mat f0 = warp(tex, G0, W, H);
  REQUIRE(t.process(f0) == FeatureStatus::kOk);
  REQUIRE(t.process(f0) == FeatureStatus::kOk);  // identical frame: settle
  const int cells_full = t.stats().cells_searched;
  // Frame 2: a region is occluded by a flat grey patch -> its features are lost.
  const cv::Rect hole(200, 160, 160, 120);
  cv::Mat f1 = f0.clone();
  f1(hole).setTo(128);
  REQUIRE(t.process(f1) == FeatureStatus::kOk);
  CHECK(t.stats().lost > 20);
  // No tracked feature survives inside the flat patch (new corners may sit on its edge).
  const cv::Rect hole_in(hole.x + 3, hole.y + 3, hole.width - 6, hole.height - 6);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto& f = t[i];
    CHECK_FALSE(hole_in.contains(cv::Point(static_cast<int>(f.cur_px.x()), static_cast<int>(f.cur_px.y()))));
  }
  // Frame 3: the region shows texture again (something new). New corners must appear only in
  // cells holding fewer than their share after tracking, and they fill the hole.
  cv::Mat f2 = f0.clone();
  kestrel::test::make_texture(hole.width, hole.height, 77).copyTo(f2(hole));
  std::vector<int> before(static_cast<std::size_t>(t.cell_count()), 0);
  REQUIRE(t.process(f2) == FeatureStatus::kOk);
  int new_in_hole = 0, new_total = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i].age > 0) ++before[static_cast<std::size_t>(t.cell_of(t[i].cur_px))];
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto& f = t[i];
    if (f.age != 0) continue;
    ++new_total;
    CHECK(before[static_cast<std::size_t>(t.cell_of(f.cur_px))] < t.cell_share());
    // A new corner sits in a hole cell or a cell that lost a feature near the hole's cells.
    if (cv::Rect(hole.x - 40, hole.y - 40, hole.width + 80, hole.height + 80)
            .contains(cv::Point(static_cast<int>(f.cur_px.x()), static_cast<int>(f.cur_px.y()))))
      ++new_in_hole;
  }
  INFO("new " << new_total << ", near the hole " << new_in_hole << ", cells searched " << t.stats().cells_searched);
  CHECK(new_total > 20);
  CHECK(new_in_hole >= static_cast<int>(0.9 * new_total));
  CHECK(t.stats().cells_searched < t.cell_count() / 3);
  CHECK(cells_full < t.cell_count() / 3);
}

namespace {

// Static textured ground with a flat (textureless) area, plus a small textured object (a car on a
// plain road) at `obj` (none if empty). Textured cells: 180 of 192, so the ground alone holds the
// 500-feature target and nothing is lost while the camera hovers.
cv::Mat road_scene(const cv::Mat& ground, const cv::Mat& car, const cv::Rect& obj) {
  cv::Mat f = ground.clone();
  f(cv::Rect(160, 120, 160, 120)).setTo(128);  // 4 x 3 cells of 40 px
  if (obj.area() > 0) car.copyTo(f(obj));
  return f;
}

int features_in(const FeatureTracker& t, const cv::Rect& r) {
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (r.contains(cv::Point(static_cast<int>(t[i].cur_px.x()), static_cast<int>(t[i].cur_px.y())))) ++n;
  return n;
}

}  // namespace

TEST_CASE("KLT: a target appearing in an empty area gets corners while the target count is reached", "[features]") {
  // Hovering camera: nothing is lost, so the budgeted fill has nothing to spend. A car that drives
  // into view on the plain road (empty cells) must still get corners within a few frames (the
  // refresh sweep, paid by the fullest cells: the total stays at the target).
  const cv::Mat ground = kestrel::test::make_texture(640, 480, 41);
  const cv::Mat car = kestrel::test::make_texture(48, 40, 42, 1.6);
  FeatureTrackerParams p;  // 640 x 480, 500 features, 16 x 12 cells
  FeatureTracker t;
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  const cv::Mat empty = road_scene(ground, car, cv::Rect());
  for (int k = 0; k < 10; ++k) REQUIRE(t.process(empty) == FeatureStatus::kOk);
  REQUIRE(t.size() == static_cast<std::size_t>(p.target_features));
  REQUIRE(t.stats().lost == 0);
  int first = -1, on = 0;
  for (int k = 0; k < 20; ++k) {
    const cv::Rect obj(170 + 2 * k, 160, 48, 40);  // 2 px/frame along the road
    REQUIRE(t.process(road_scene(ground, car, obj)) == FeatureStatus::kOk);
    on = features_in(t, obj);
    if (first < 0 && on >= 3) first = k;
    CHECK(t.size() <= static_cast<std::size_t>(p.target_features));
  }
  INFO("first frame with >= 3 corners on the car: " << first << ", corners on it at the end: " << on);
  CHECK(first >= 0);
  CHECK(first <= 6);
  CHECK(on >= 3);  // and it keeps them while it moves
}

TEST_CASE("KLT: a boosted target that stops keeps corners after the boost is pruned", "[features]") {
  // The car moves over textured ground with density requests on it (as the front end asks for
  // around moving features), then stops: the requests end, the boost expires and the over-full
  // cells are pruned back to their share. It must keep a few corners, so that it is seen moving
  // when it drives off again. (Youngest-first pruning keeps 9 here: the ground corners detected
  // around the car during the boost are younger than its own; thinning the closest pairs first
  // kept only 4, the car's corners being the densest.)
  const cv::Mat ground = kestrel::test::make_texture(640, 480, 51);
  const cv::Mat car = kestrel::test::make_texture(48, 40, 52, 1.6);
  FeatureTrackerParams p;
  FeatureTracker t;
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  auto scene = [&](const cv::Rect& obj) {
    cv::Mat f = ground.clone();
    car.copyTo(f(obj));
    return f;
  };
  cv::Rect obj(200, 220, 48, 40);
  for (int k = 0; k < 5; ++k) REQUIRE(t.process(scene(obj)) == FeatureStatus::kOk);
  int on_moving = 0;
  for (int k = 0; k < 30; ++k) {  // moving at 3 px/frame, boosted
    obj.x += 3;
    REQUIRE(t.process(scene(obj)) == FeatureStatus::kOk);
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i].age > 0 && obj.contains(cv::Point(static_cast<int>(t[i].cur_px.x()), static_cast<int>(t[i].cur_px.y()))))
        t.request_density(t[i].cur_px, 40.f);
    on_moving = features_in(t, obj);
  }
  int pruned = 0;
  for (int k = 0; k < 20; ++k) {  // stopped: no requests
    REQUIRE(t.process(scene(obj)) == FeatureStatus::kOk);
    pruned += t.stats().pruned;
  }
  const int on_stopped = features_in(t, obj);
  INFO("corners on the car while moving " << on_moving << ", after the stop " << on_stopped << ", pruned " << pruned);
  REQUIRE(on_moving >= 12);
  CHECK(pruned > 0);
  CHECK(on_stopped >= 6);
  CHECK(t.size() <= static_cast<std::size_t>(p.target_features + p.boost_extra_features));
}

TEST_CASE("KLT: IDs are stable across frames and never reused", "[features]") {
  kestrel::test::SceneParams sp;
  sp.n_targets = 0;
  sp.cam_speed_px = 9;
  kestrel::test::SyntheticScene scene(sp);
  FeatureTrackerParams p;
  FeatureTracker t;
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  cv::Mat img;
  std::set<std::uint32_t> seen;
  std::vector<std::pair<std::uint32_t, Eigen::Vector2f>> last;
  std::uint32_t max_id = 0;
  for (int k = 0; k < 25; ++k) {
    scene.render(k, img);
    REQUIRE(t.process(img) == FeatureStatus::kOk);
    std::set<std::uint32_t> now;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto& f = t[i];
      REQUIRE(f.id != 0);
      REQUIRE(now.insert(f.id).second);  // unique within the frame
      if (f.age == 0) {
        REQUIRE(seen.count(f.id) == 0);  // never reused
        REQUIRE(f.id > max_id);
      } else {
        // Carried over: same id, and its previous position is where it was last frame.
        auto it = std::find_if(last.begin(), last.end(), [&](const auto& e) { return e.first == f.id; });
        REQUIRE(it != last.end());
        REQUIRE((it->second - f.prev_px).norm() < 1e-4f);
      }
    }
    for (auto id : now) {
      seen.insert(id);
      max_id = std::max(max_id, id);
    }
    last.clear();
    for (std::size_t i = 0; i < t.size(); ++i) last.emplace_back(t[i].id, t[i].cur_px);
    REQUIRE(t.size() <= static_cast<std::size_t>(p.target_features));
  }
  CHECK(t.size() > 400);
}

TEST_CASE("KLT: bad input is rejected without touching the state", "[features]") {
  FeatureTrackerParams p;
  FeatureTracker t;
  CHECK(t.process(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))) == FeatureStatus::kNotInitialized);
  FeatureTrackerParams bad = p;
  bad.lk_window = 10;
  CHECK(t.init(bad) == FeatureStatus::kInvalidParams);
  bad = p;
  bad.target_features = static_cast<int>(kestrel::algo::kMaxFeatures) + 1;
  CHECK(t.init(bad) == FeatureStatus::kInvalidParams);
  bad = p;
  bad.fb_threshold_px = std::nanf("");
  CHECK(t.init(bad) == FeatureStatus::kInvalidParams);
  REQUIRE(t.init(p) == FeatureStatus::kOk);
  const cv::Mat tex = kestrel::test::make_texture(640, 480, 3);
  REQUIRE(t.process(tex) == FeatureStatus::kOk);
  const std::size_t n = t.size();
  CHECK(t.process(cv::Mat()) == FeatureStatus::kBadImage);
  CHECK(t.process(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0))) == FeatureStatus::kBadImage);
  CHECK(t.process(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))) == FeatureStatus::kBadImage);
  CHECK(t.size() == n);
  // A uniform image: every feature is lost, nothing is detected.
  REQUIRE(t.process(cv::Mat(480, 640, CV_8UC1, cv::Scalar(90))) == FeatureStatus::kOk);
  CHECK(t.size() == 0);
  // A view with a row step (ROI of a bigger buffer) is accepted.
  cv::Mat big = kestrel::test::make_texture(700, 500, 4);
  REQUIRE(t.process(big(cv::Rect(10, 10, 640, 480))) == FeatureStatus::kOk);
  CHECK(t.size() > 300);
}

TEST_CASE("KLT: steady state is allocation-free", "[features][alloc]") {
  kestrel::test::SceneParams sp;
  sp.cam_speed_px = 12;
  kestrel::test::SyntheticScene scene(sp);
  std::vector<cv::Mat> frames(8);
  for (int k = 0; k < 8; ++k) scene.render(k, frames[static_cast<std::size_t>(k)]);
  for (int feats : {200, 1000}) {
    FeatureTrackerParams p;
    p.target_features = feats;
    FeatureTracker t;
    REQUIRE(t.init(p) == FeatureStatus::kOk);
    t.process(frames[0]);
    t.process(frames[1]);
    const Eigen::Matrix3f prior = scene.H_px(3).cast<float>();
    REQUIRE_NO_ALLOC({
      for (int k = 2; k < 8; ++k) t.process(frames[static_cast<std::size_t>(k)], k == 3 ? &prior : nullptr);
    });
    CHECK(t.size() >= static_cast<std::size_t>(0.8 * feats));
  }
}
