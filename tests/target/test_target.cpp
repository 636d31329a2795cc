// algo/target: the appearance model follows a textured target across a moving, scaling view
// and not its look-alike neighbour, in colour when the frame is BGR; the designated target keeps its track and ID through a stop
// (no motion measurements) and is re-found after an occlusion; designation commands from pixels
// and image fractions; no allocation after init.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/camera/camera_model.h"
#include "algo/mtt/tracker.h"
#include "algo/select/designation.h"
#include "algo/target/designated_target.h"
#include "algo/target/target_model.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using namespace kestrel::algo::target;

namespace {

constexpr int kW = 320, kH = 240;

cv::Mat texture(int w, int h, unsigned seed, int lo, int hi) {
  std::mt19937 rng(seed);
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(lo + static_cast<int>(rng() % static_cast<unsigned>(hi - lo)));
  cv::GaussianBlur(m, m, cv::Size(5, 5), 1.2);
  return m;
}

// The background with `obj` pasted, scaled by s, centred at (cx, cy).
void paste(cv::Mat& frame, const cv::Mat& obj, float cx, float cy, float s) {
  cv::Mat o;
  cv::resize(obj, o, cv::Size(), s, s, cv::INTER_AREA);
  const int x0 = static_cast<int>(std::lround(cx - 0.5f * o.cols)), y0 = static_cast<int>(std::lround(cy - 0.5f * o.rows));
  o.copyTo(frame(cv::Rect(x0, y0, o.cols, o.rows)));
}

}  // namespace

TEST_CASE("target model: follows a moving, growing target and not its look-alike", "[target]") {
  const cv::Mat bg = texture(kW, kH, 1, 60, 120), obj = texture(20, 36, 2, 0, 255);
  TargetModel m;
  REQUIRE(m.init(TargetModelParams{}));
  cv::Mat f = bg.clone();
  float cx = 100, cy = 120, s = 1.0f;
  paste(f, obj, cx, cy, s);
  paste(f, obj, cx + 45, cy, s);  // a look-alike two widths to the right, moving with it
  REQUIRE(m.start(f, PxRect{cx, cy, 20, 36}));
  PxRect box{cx, cy, 20, 36};
  for (int k = 1; k <= 30; ++k) {
    cx += 3.0f;
    cy += 1.0f;
    s *= 1.01f;
    f = bg.clone();
    paste(f, obj, cx, cy, s);
    paste(f, obj, cx + 45 * s, cy, s);
    kestrel::test::AllocGuard g2;
    // Prediction: the last box moved by the known motion (what the homography and velocity give).
    const PxRect pred{box.cx + 3.0f, box.cy + 1.0f, box.w, box.h};
    const ModelMatch r = m.search(f, pred, 12.0f);
    m.learn(f, r.box, r.raw);
    REQUIRE(g2.count() == 0);
    REQUIRE(r.found);
    REQUIRE(r.raw > 0.8f);
    REQUIRE(std::hypot(r.box.cx - cx, r.box.cy - cy) < 1.5f);
    box = r.box;
  }
  REQUIRE(box.h == Approx(36.0f * s).epsilon(0.08));
}

TEST_CASE("target model: a BGR frame is matched in colour (a target of the ground's grey level)", "[target]") {
  // The target is a pattern of two colours of the same grey level (about 100) on a grey ground:
  // in grey it is flat, in colour it is the only pattern there.
  std::mt19937 rng(5);
  cv::Mat pat(30, 18, CV_8UC3);
  for (int y = 0; y < pat.rows; ++y)
    for (int x = 0; x < pat.cols; ++x)
      pat.at<cv::Vec3b>(y, x) = (rng() % 2) != 0 ? cv::Vec3b(100, 100, 100) : cv::Vec3b(45, 70, 180);
  cv::GaussianBlur(pat, pat, cv::Size(3, 3), 0.8);
  const cv::Mat bg(kH, kW, CV_8UC3, cv::Scalar(100, 100, 100));
  float cx = 80, cy = 120;
  const auto frame = [&]() {
    cv::Mat f = bg.clone();
    pat.copyTo(f(cv::Rect(static_cast<int>(cx) - 9, static_cast<int>(cy) - 15, 18, 30)));
    return f;
  };
  cv::Mat f = frame(), grey;
  cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
  TargetModel g, c;
  REQUIRE(g.init(TargetModelParams{}));
  REQUIRE(c.init(TargetModelParams{}));
  REQUIRE_FALSE(g.start(grey, PxRect{cx, cy, 18, 30}));  // nothing to match in grey
  REQUIRE(c.start(f, PxRect{cx, cy, 18, 30}));
  REQUIRE(c.search(grey, PxRect{cx, cy, 18, 30}, 8.0f).found == false);  // a colour model matches colour frames only
  PxRect box{cx, cy, 18, 30};
  for (int k = 1; k <= 20; ++k) {
    cx += 3.0f;
    f = frame();
    kestrel::test::AllocGuard guard;
    const ModelMatch r = c.search(f, PxRect{box.cx + 2.0f, box.cy, box.w, box.h}, 10.0f);
    c.learn(f, r.box, r.raw);
    REQUIRE(guard.count() == 0);
    REQUIRE(r.found);
    REQUIRE(r.raw > 0.8f);
    REQUIRE(std::hypot(r.box.cx - cx, r.box.cy - cy) < 1.5f);
    box = r.box;
  }
}

TEST_CASE("designated target: kept through a stop, re-found after an occlusion, same ID while tracked", "[target]") {
  const cv::Mat bg = texture(kW, kH, 3, 60, 120), obj = texture(18, 30, 4, 0, 255);
  CameraModel cam;
  REQUIRE(cam.init(intrinsics_from_hfov(kW, kH, 60.0)) == CameraStatus::kOk);
  mtt::Tracker tracker{mtt::TrackerParams{}};
  DesignatedTarget dt;
  REQUIRE(dt.init(TargetParams{}, cam));
  TrackList tracks;
  MeasurementScan scan;
  FrameMotion motion;  // a still camera: identity homography
  motion.valid = true;
  float cx = 80, cy = 120;
  std::uint32_t id = 0;
  int tracked = 0;
  for (int k = 0; k < 90; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * 100000000;  // 10 fps
    // Moves for 20 frames, stops for 40 (no motion measurement at all), hidden 5, moves again.
    if (k < 20 || k >= 65) cx += 3.0f;
    cv::Mat f = bg.clone();
    const bool hidden = k >= 60 && k < 65;
    if (!hidden) paste(f, obj, cx, cy, 1.0f);
    scan.t_ns = t;
    motion.t_ns = t;
    SelectCommand cmd;
    if (k == 0) cmd = designate_box_px(cam, cx - 9, cy - 15, 18, 30);
    kestrel::test::AllocGuard ga;
    const Measurement* dm = dt.measure(f, motion, tracks, t);
    (void)tracker.step(scan, motion, tracks, dm);
    const SelectCommand out = dt.after_step(f, tracker, tracks, cmd, t);
    REQUIRE(ga.count() == 0);
    if (k == 0) {
      REQUIRE(out.kind == SelectCommand::Kind::kSelectId);
      id = out.id;
      REQUIRE(id != 0);
    }
    if (k < 60) {
      // Moving or stopped: the same track and ID, good, on the target.
      REQUIRE(dt.status().state == TargetState::kTracking);
      REQUIRE(tracker.designated_id() == id);
      bool found = false;
      for (const TrackReport& tr : tracks.tracks)
        if (tr.id == id) {
          found = tr.good;
          const Eigen::Vector2d px = cam.project(tr.pos.cast<double>());
          REQUIRE(std::hypot(px.x() - cx, px.y() - cy) < 2.0);
        }
      REQUIRE(found);
    }
    if (k >= 62 && k < 65) REQUIRE(dt.status().state == TargetState::kLost);
    if (k >= 70) {
      REQUIRE(dt.status().state == TargetState::kTracking);
      ++tracked;
      Eigen::Vector2d pos(0, 0);
      for (const TrackReport& tr : tracks.tracks)
        if (tr.id == tracker.designated_id()) pos = tr.pos.cast<double>();
      const Eigen::Vector2d px = cam.project(pos);
      REQUIRE(std::hypot(px.x() - cx, px.y() - cy) < 3.0);
    }
  }
  REQUIRE(tracked == 20);
  REQUIRE(dt.status().reacquisitions >= 1);
}

TEST_CASE("designation commands from pixels and image fractions", "[target]") {
  CameraModel cam;
  REQUIRE(cam.init(intrinsics_from_hfov(640, 360, 65.0)) == CameraStatus::kOk);
  const SelectCommand a = designate_box_px(cam, 300, 160, 40, 20);
  REQUIRE(a.kind == SelectCommand::Kind::kSelectBox);
  const Eigen::Vector2d p0 = cam.project({a.box.x0, a.box.y0}), p1 = cam.project({a.box.x1, a.box.y1});
  REQUIRE(p0.x() == Approx(300).margin(1e-3));
  REQUIRE(p0.y() == Approx(160).margin(1e-3));
  REQUIRE(p1.x() == Approx(340).margin(1e-3));
  REQUIRE(p1.y() == Approx(180).margin(1e-3));
  const SelectCommand b = designate_box_01(cam, 300.0 / 640, 160.0 / 360, 340.0 / 640, 180.0 / 360);
  REQUIRE(b.kind == SelectCommand::Kind::kSelectBox);
  REQUIRE(b.box.x0 == Approx(a.box.x0).margin(1e-6));
  REQUIRE(b.box.y1 == Approx(a.box.y1).margin(1e-6));
  const SelectCommand c = designate_point_01(cam, 0.5, 0.5);
  REQUIRE(c.kind == SelectCommand::Kind::kSelectPoint);
  Eigen::Vector2d n;
  REQUIRE(cam.unproject({320.0, 180.0}, n) == CameraStatus::kOk);
  REQUIRE((c.box.center().cast<double>() - n).norm() < 1e-6);
  REQUIRE(designate_box_px(cam, 10, 10, 0, 5).kind == SelectCommand::Kind::kNone);
  REQUIRE(designate_box_px(cam, NAN, 10, 5, 5).kind == SelectCommand::Kind::kNone);
  REQUIRE(designate_box_px(cam, 700, 10, 5, 5).kind == SelectCommand::Kind::kNone);
  REQUIRE(designate_point_px(cam, -1, 10).kind == SelectCommand::Kind::kNone);
}
