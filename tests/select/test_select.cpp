// Track selection: closest-to-centre with hysteresis, user ID commands, appearance profile,
// re-identification after a 2 s occlusion in a rendered two-blob scene (the selector must
// choose by appearance, not by ID or position), bad input, and the allocation guard.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/select/appearance.h"
#include "algo/select/track_selector.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;

namespace {

constexpr int kW = 160, kH = 120;
constexpr float kF = 100.0f, kCx = 80.0f, kCy = 60.0f;
constexpr std::int64_t kDtNs = 33'333'333;

const cv::Scalar kRed(40, 40, 210), kBlue(210, 80, 30), kGreen(40, 180, 60);

SelectParams scene_params() {
  SelectParams p;
  p.appearance.fx = kF;
  p.appearance.fy = kF;
  p.appearance.cx = kCx;
  p.appearance.cy = kCy;
  return p;
}

// Textured grey background, fixed per seed; blobs drawn on top.
struct Scene {
  cv::Mat bg, frame;
  explicit Scene(unsigned seed) : bg(kH, kW, CV_8UC3), frame(kH, kW, CV_8UC3) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> n(-20, 20);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const int g = 110 + ((x / 8 + y / 8) % 2) * 20 + n(rng);
        bg.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(g), static_cast<uchar>(g + 5), static_cast<uchar>(g - 5));
      }
  }
  void begin() { bg.copyTo(frame); }
  void blob(const cv::Point2f& c, const cv::Scalar& col, int r = 7) {
    cv::circle(frame, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), r, col, cv::FILLED, cv::LINE_8);
  }
  void occluder(const cv::Rect& r) { cv::rectangle(frame, r, cv::Scalar(90, 90, 90), cv::FILLED); }
};

TrackReport track_at(std::uint32_t id, const cv::Point2f& c, float r_px = 8.0f) {
  TrackReport t;
  t.id = id;
  t.good = true;
  t.pos = Eigen::Vector2f((c.x - kCx) / kF, (c.y - kCy) / kF);
  t.box.x0 = t.pos.x() - r_px / kF;
  t.box.x1 = t.pos.x() + r_px / kF;
  t.box.y0 = t.pos.y() - r_px / kF;
  t.box.y1 = t.pos.y() + r_px / kF;
  return t;
}

}  // namespace

TEST_CASE("appearance: same colour matches, another colour does not; grey frames; bad input") {
  AppearanceExtractor ex;
  AppearanceParams ap;
  ap.fx = kF;
  ap.fy = kF;
  ap.cx = kCx;
  ap.cy = kCy;
  REQUIRE(ex.init(ap) == AppearanceStatus::kOk);
  Scene s(7);
  s.begin();
  s.blob({40, 40}, kRed);
  s.blob({120, 80}, kRed, 9);  // same colour, other size and background phase
  s.blob({40, 90}, kBlue);
  s.blob({120, 30}, kGreen);
  Histogram r1, r2, b, g;
  REQUIRE(ex.extract(s.frame, track_at(1, {40, 40}).box, r1) == AppearanceStatus::kOk);
  REQUIRE(ex.extract(s.frame, track_at(2, {120, 80}).box, r2) == AppearanceStatus::kOk);
  REQUIRE(ex.extract(s.frame, track_at(3, {40, 90}).box, b) == AppearanceStatus::kOk);
  REQUIRE(ex.extract(s.frame, track_at(4, {120, 30}).box, g) == AppearanceStatus::kOk);
  const float same = hist_similarity(r1, r2), rb = hist_similarity(r1, b), rg = hist_similarity(r1, g);
  INFO("red-red " << same << " red-blue " << rb << " red-green " << rg);
  CHECK(same > 0.85f);
  CHECK(rb < 0.6f);
  CHECK(rg < 0.6f);
  CHECK(hist_similarity(r1, r1) == Approx(1.0f).margin(1e-4));
  // Grey frames: a bright blob vs a dark blob.
  cv::Mat grey(kH, kW, CV_8UC1, cv::Scalar(120));
  cv::circle(grey, {40, 40}, 7, cv::Scalar(250), cv::FILLED);
  cv::circle(grey, {120, 80}, 7, cv::Scalar(250), cv::FILLED);
  cv::circle(grey, {40, 90}, 7, cv::Scalar(10), cv::FILLED);
  Histogram g1, g2, g3;
  REQUIRE(ex.extract(grey, track_at(1, {40, 40}).box, g1) == AppearanceStatus::kOk);
  REQUIRE(ex.extract(grey, track_at(2, {120, 80}).box, g2) == AppearanceStatus::kOk);
  REQUIRE(ex.extract(grey, track_at(3, {40, 90}).box, g3) == AppearanceStatus::kOk);
  CHECK(g1.kind == HistKind::kGrey);
  CHECK(hist_similarity(g1, g2) > 0.9f);
  CHECK(hist_similarity(g1, g3) < 0.8f);
  CHECK(hist_similarity(g1, r1) == 0.0f);  // different kinds never match
  // Bad input.
  Histogram h;
  TrackReport t = track_at(1, {40, 40});
  t.box.x0 = NAN;
  CHECK(ex.extract(s.frame, t.box, h) == AppearanceStatus::kInvalidArgument);
  CHECK_FALSE(h.valid());
  CHECK(ex.extract(cv::Mat(), track_at(1, {40, 40}).box, h) == AppearanceStatus::kInvalidArgument);
  cv::Mat f32(kH, kW, CV_32FC1, cv::Scalar(0));
  CHECK(ex.extract(f32, track_at(1, {40, 40}).box, h) == AppearanceStatus::kInvalidArgument);
  CHECK(ex.extract(s.frame, track_at(1, {-500, -500}).box, h) == AppearanceStatus::kOutOfFrame);
  TrackReport huge = track_at(1, {40, 40});
  huge.box.x1 = 1e30f;
  CHECK(ex.extract(s.frame, huge.box, h) != AppearanceStatus::kOk);
  // A box half outside the frame is clipped, still usable.
  CHECK(ex.extract(s.frame, track_at(1, {2, 2}).box, h) == AppearanceStatus::kOk);
  AppearanceParams bad = ap;
  bad.fx = 0;
  CHECK(AppearanceExtractor{}.init(bad) == AppearanceStatus::kInvalidArgument);
}

TEST_CASE("closest to centre: picks min ||eps||, confirms, and does not flicker") {
  SelectParams p = scene_params();
  p.reselect_closer = true;
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  std::mt19937 rng(99);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  TrackList tl;
  std::int64_t t = 0;
  int switches_seen = 0;
  std::uint32_t last = 0;
  for (int i = 0; i < 300; ++i) {
    t += kDtNs;
    tl.tracks.clear();
    TrackReport a, b, c;
    a.id = 11; a.good = true; a.pos = Eigen::Vector2f(0.10f + noise(rng), 0.0f);   // nearly tied
    b.id = 12; b.good = true; b.pos = Eigen::Vector2f(-0.11f + noise(rng), 0.02f);
    c.id = 13; c.good = false; c.pos = Eigen::Vector2f(0.0f, 0.0f);  // not good: never chosen
    tl.tracks.push_back(a);
    tl.tracks.push_back(b);
    tl.tracks.push_back(c);
    const Selection& s = sel.step(tl, nullptr, {}, t);
    if (i < p.confirm_frames - 1) {
      CHECK_FALSE(s.has_target);
    }
    if (s.has_target) {
      CHECK(s.selected_id != 13u);
      if (last != 0 && s.selected_id != last) ++switches_seen;
      last = s.selected_id;
    }
  }
  CHECK(sel.selection().state == SelectState::kLocked);
  CHECK(switches_seen == 0);
  // A rival that is clearly closer for long enough takes over (once).
  const std::uint32_t locked = sel.selection().selected_id;
  const std::uint32_t other = locked == 11u ? 12u : 11u;
  int taken_at = -1;
  for (int i = 0; i < 60; ++i) {
    t += kDtNs;
    tl.tracks.clear();
    TrackReport a, b;
    a.id = locked; a.good = true; a.pos = Eigen::Vector2f(0.4f, 0.0f);
    b.id = other; b.good = true; b.pos = Eigen::Vector2f(0.05f, 0.0f);
    tl.tracks.push_back(a);
    tl.tracks.push_back(b);
    const Selection& s = sel.step(tl, nullptr, {}, t);
    if (s.selected_id == other && taken_at < 0) taken_at = i;
  }
  CHECK(taken_at == p.switch_frames - 1);
  CHECK(sel.selection().switches == 1u);
  // Default (reselect_closer = false): the lock is kept against a closer rival.
  SelectParams q = scene_params();
  TrackSelector s2;
  REQUIRE(s2.init(q) == SelectStatus::kOk);
  TrackReport a, b;
  a.id = 1; a.good = true; a.pos = Eigen::Vector2f(0.05f, 0.0f);
  b.id = 2; b.good = true; b.pos = Eigen::Vector2f(0.5f, 0.0f);
  tl.tracks.clear();
  tl.tracks.push_back(a);
  tl.tracks.push_back(b);
  for (int i = 0; i < 5; ++i) s2.step(tl, nullptr, {}, t += kDtNs);
  REQUIRE(s2.selection().selected_id == 1u);
  tl.tracks[0].pos = Eigen::Vector2f(0.6f, 0.0f);
  tl.tracks[1].pos = Eigen::Vector2f(0.0f, 0.0f);
  for (int i = 0; i < 100; ++i) s2.step(tl, nullptr, {}, t += kDtNs);
  CHECK(s2.selection().selected_id == 1u);
}

TEST_CASE("user-selected ID: immediate lock, held against closer tracks, lost, clear") {
  SelectParams p = scene_params();
  p.reid_enabled = false;
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  TrackList tl;
  TrackReport a, b;
  a.id = 5; a.good = true; a.pos = Eigen::Vector2f(0.5f, 0.3f);
  b.id = 6; b.good = true; b.pos = Eigen::Vector2f(0.0f, 0.0f);
  tl.tracks.push_back(a);
  tl.tracks.push_back(b);
  SelectCommand cmd;
  cmd.kind = SelectCommand::Kind::kSelectId;
  cmd.id = 5;
  const Selection& s = sel.step(tl, nullptr, cmd, 1);
  CHECK(s.has_target);
  CHECK(s.selected_id == 5u);
  CHECK(s.policy == SelectPolicy::kUserId);
  for (int i = 0; i < 100; ++i) sel.step(tl, nullptr, {}, 2 + i);
  CHECK(sel.selection().selected_id == 5u);
  // ID gone: lost in the same step, never the other track.
  tl.tracks.erase(0);
  CHECK_FALSE(sel.step(tl, nullptr, {}, 200).has_target);
  for (int i = 0; i < 50; ++i) CHECK_FALSE(sel.step(tl, nullptr, {}, 201 + i).has_target);
  // A command for an ID that does not exist yet waits for it.
  cmd.id = 9;
  CHECK_FALSE(sel.step(tl, nullptr, cmd, 300).has_target);
  TrackReport c;
  c.id = 9; c.good = true; c.pos = Eigen::Vector2f(0.2f, 0.2f);
  tl.tracks.push_back(c);
  CHECK(sel.step(tl, nullptr, {}, 301).selected_id == 9u);
  SelectCommand clr;
  clr.kind = SelectCommand::Kind::kClear;
  CHECK_FALSE(sel.step(tl, nullptr, clr, 302).has_target);
  CHECK(sel.selection().state == SelectState::kSearching);
  // Back to the automatic policy.
  SelectCommand pol;
  pol.kind = SelectCommand::Kind::kSetPolicy;
  pol.policy = SelectPolicy::kClosestToCenter;
  sel.step(tl, nullptr, pol, 303);
  for (int i = 0; i < 5; ++i) sel.step(tl, nullptr, {}, 304 + i);
  CHECK(sel.selection().selected_id == 6u);
}

namespace {

struct ReidResult {
  std::uint32_t reacquired_id = 0;
  int reacquired_after_frames = -1;
  bool ever_chose_distractor = false;
  bool had_target_during_occlusion = false;
  float score_locked = 0;
  float best_score_occluded = 0;  // best candidate (the distractor) vs the profile while lost
  float score_reacquired = 0;
};

// 3 s both visible (target id 1, distractor id 2), 2 s occlusion of the target (the tracker
// drops it; the distractor is re-created as id 4 halfway), then the target returns as id 3
// FARTHER from the centre and from its last position than the distractor.
ReidResult run_reid(const cv::Scalar& target_col, const cv::Scalar& distractor_col, bool reid, bool mirror,
                    SelectPolicy policy) {
  SelectParams p = scene_params();
  p.reid_enabled = reid;
  p.policy = policy;
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  Scene sc(mirror ? 21 : 12);
  TrackList tl;
  ReidResult r;
  const float m = mirror ? -1.0f : 1.0f;
  auto X = [&](float x) { return kCx + m * (x - kCx); };
  std::int64_t t = 0;
  std::uint32_t dist_id = 2;
  for (int i = 0; i < 180; ++i) {
    t += kDtNs;
    const float ts = static_cast<float>(i) / 30.0f;
    sc.begin();
    tl.tracks.clear();
    tl.t_ns = t;
    // Target drifts right from near the centre; distractor starts on the left and ends up
    // where the target disappeared, right at the image centre.
    cv::Point2f pt(X(78.0f + 6.0f * ts), 60.0f), pd(X(40.0f + 7.0f * ts), 62.0f);
    if (ts >= 5.0f) {
      pt = cv::Point2f(X(120.0f), 85.0f);
      pd = cv::Point2f(X(80.0f), 60.0f);
    }
    const bool occluded = ts >= 3.0f && ts < 5.0f;
    if (ts >= 4.0f) dist_id = 4;  // the tracker lost and re-made the distractor
    sc.blob(pd, distractor_col);
    tl.tracks.push_back(track_at(dist_id, pd));
    if (!occluded) {
      sc.blob(pt, target_col);
      tl.tracks.push_back(track_at(ts < 3.0f ? 1u : 3u, pt));
    } else {
      sc.occluder(cv::Rect(static_cast<int>(pt.x) - 12, 40, 24, 40));
    }
    SelectCommand cmd;
    if (i == 0 && policy == SelectPolicy::kUserId) {
      cmd.kind = SelectCommand::Kind::kSelectId;
      cmd.id = 1;
    }
    const Selection& s = sel.step(tl, &sc.frame, cmd, t);
    if (ts > 0.5f && ts < 3.0f) {
      REQUIRE(s.has_target);
      REQUIRE(s.selected_id == 1u);
      r.score_locked = s.match_score;
    }
    if (occluded && s.has_target) r.had_target_during_occlusion = true;
    if (occluded && s.score_valid) r.best_score_occluded = std::fmax(r.best_score_occluded, s.match_score);
    if (s.has_target && (s.selected_id == 2u || s.selected_id == 4u)) r.ever_chose_distractor = true;
    if (ts >= 5.0f && s.has_target && r.reacquired_id == 0) {
      r.reacquired_id = s.selected_id;
      r.reacquired_after_frames = i - 150;
      r.score_reacquired = s.match_score;
    }
  }
  return r;
}

}  // namespace

TEST_CASE("re-identification after a 2 s occlusion selects the same target by appearance") {
  struct Case { cv::Scalar tc, dc; bool mirror; SelectPolicy pol; };
  const Case cases[] = {
      {kRed, kBlue, false, SelectPolicy::kClosestToCenter},
      {kBlue, kRed, false, SelectPolicy::kClosestToCenter},  // colours swapped: same geometry
      {kRed, kBlue, true, SelectPolicy::kClosestToCenter},   // mirrored geometry
      {kGreen, kRed, false, SelectPolicy::kUserId},          // operator picked it
  };
  for (const Case& c : cases) {
    const ReidResult r = run_reid(c.tc, c.dc, true, c.mirror, c.pol);
    INFO("mirror " << c.mirror << " policy " << static_cast<int>(c.pol) << " locked score " << r.score_locked
                    << " distractor score " << r.best_score_occluded << " re-acquired score " << r.score_reacquired);
    CHECK(r.score_locked > 0.8f);
    CHECK(r.best_score_occluded > 0.0f);  // the distractor was scored...
    CHECK(r.best_score_occluded < scene_params().reid_min_score);  // ...and rejected by appearance
    CHECK(r.score_reacquired >= scene_params().reid_min_score);
    CHECK_FALSE(r.had_target_during_occlusion);
    CHECK_FALSE(r.ever_chose_distractor);
    CHECK(r.reacquired_id == 3u);
    CHECK(r.reacquired_after_frames >= 2);   // hysteresis: confirmed over several frames
    CHECK(r.reacquired_after_frames <= 10);
  }
  // Without re-identification the closest-to-centre policy takes the distractor: what made
  // the difference above is the appearance, not the geometry of the scene.
  const ReidResult r = run_reid(kRed, kBlue, false, false, SelectPolicy::kClosestToCenter);
  CHECK(r.ever_chose_distractor);
  CHECK(r.reacquired_id != 3u);
}

TEST_CASE("re-identification gives up after the timeout and searches anew") {
  SelectParams p = scene_params();
  p.reid_timeout_s = 1.0f;
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  Scene sc(5);
  TrackList tl;
  std::int64_t t = 0;
  for (int i = 0; i < 30; ++i) {
    t += kDtNs;
    sc.begin();
    sc.blob({80, 60}, kRed);
    tl.tracks.clear();
    tl.tracks.push_back(track_at(1, {80, 60}));
    sel.step(tl, &sc.frame, {}, t);
  }
  REQUIRE(sel.selection().profile_valid);
  int found_at = -1;
  for (int i = 0; i < 60; ++i) {
    t += kDtNs;
    sc.begin();
    sc.blob({60, 60}, kBlue);
    tl.tracks.clear();
    tl.tracks.push_back(track_at(2, {60, 60}));
    const Selection& s = sel.step(tl, &sc.frame, {}, t);
    if (s.has_target && found_at < 0) found_at = i;
    if (i < 25) CHECK(s.state == SelectState::kLost);
  }
  CHECK(found_at >= 30);
  CHECK(found_at <= 30 + p.confirm_frames + 1);
  CHECK(sel.selection().selected_id == 2u);
}

TEST_CASE("bad input: NaN tracks are ignored, missing frame reported, init rejects bad params") {
  SelectParams p = scene_params();
  TrackSelector sel;
  CHECK(sel.step(TrackList{}, nullptr, {}, 0).status == SelectStatus::kNotInitialized);
  SelectParams bad = p;
  bad.confirm_frames = 0;
  CHECK(sel.init(bad) == SelectStatus::kInvalidArgument);
  bad = p;
  bad.appearance.fx = NAN;
  CHECK(sel.init(bad) == SelectStatus::kInvalidArgument);
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  TrackList tl;
  TrackReport n;
  n.id = 1; n.good = true; n.pos = Eigen::Vector2f(NAN, 0);
  TrackReport z;
  z.id = 0; z.good = true;  // id 0: not yet good per the tracker's contract
  tl.tracks.push_back(n);
  tl.tracks.push_back(z);
  for (int i = 0; i < 10; ++i) CHECK_FALSE(sel.step(tl, nullptr, {}, i).has_target);
  // A locked target lost without a frame: cannot re-identify, says so.
  Scene sc(3);
  sc.begin();
  sc.blob({80, 60}, kRed);
  tl.tracks.clear();
  tl.tracks.push_back(track_at(7, {80, 60}));
  for (int i = 0; i < 20; ++i) sel.step(tl, &sc.frame, {}, 100 + i);
  REQUIRE(sel.selection().profile_valid);
  tl.tracks.clear();
  tl.tracks.push_back(track_at(8, {40, 60}));
  CHECK(sel.step(tl, nullptr, {}, 200).status == SelectStatus::kNoFrame);  // lost, cannot re-identify
  CHECK(sel.selection().state == SelectState::kLost);
  CHECK(sel.step(tl, nullptr, {}, 201).status == SelectStatus::kNoFrame);
  CHECK_FALSE(sel.selection().has_target);
  // A NaN box on a candidate is skipped by re-identification.
  tl.tracks[0].box.x0 = NAN;
  CHECK_FALSE(sel.step(tl, &sc.frame, {}, 202).has_target);
}

TEST_CASE("allocation guard: 10 000 selection steps with frames allocate nothing") {
  SelectParams p = scene_params();
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  Scene sc(17);
  // Pre-render two frames (target visible / occluded) so the loop only selects.
  sc.begin();
  sc.blob({70, 60}, kRed);
  sc.blob({100, 50}, kBlue);
  cv::Mat both = sc.frame.clone();
  sc.begin();
  sc.blob({100, 50}, kBlue);
  cv::Mat one = sc.frame.clone();
  TrackList tl;
  std::int64_t t = 0;
  int locked = 0, lost = 0, reacq = 0;
  std::uint32_t next_id = 1;
  std::uint32_t tid = next_id++;
  const std::uint32_t did = 1000;
  // Armed from the first step after init(): init() owns every allocation (incl. OpenCV's
  // first-use tables).
  TrackSelector fresh;
  REQUIRE(fresh.init(p) == SelectStatus::kOk);
  kestrel::test::AllocGuard g;
  for (int i = 0; i < 10; ++i) {
    tl.tracks.clear();
    tl.tracks.push_back(track_at(tid, {70, 60}));
    tl.tracks.push_back(track_at(did, {100, 50}));
    fresh.step(tl, &both, {}, t += kDtNs);
    sel.step(tl, &both, {}, t);
  }
  REQUIRE(fresh.selection().profile_valid);
  for (int i = 0; i < 10000; ++i) {
    const int phase = i % 100;
    tl.tracks.clear();
    tl.t_ns = t;
    const bool visible = phase < 70;
    if (phase == 70) tid = next_id++;  // returns under a new ID
    tl.tracks.push_back(track_at(did, {100, 50}));
    if (visible) tl.tracks.push_back(track_at(tid, {70, 60}));
    const Selection& s = sel.step(tl, visible ? &both : &one, {}, t += kDtNs);
    if (s.state == SelectState::kLocked) ++locked;
    if (s.state == SelectState::kLost) ++lost;
    reacq = static_cast<int>(s.reacquisitions);
  }
  const auto n = g.count();
  g.disarm();
  CHECK(n == 0u);
  CHECK(locked > 5000);
  CHECK(lost > 2000);
  CHECK(reacq >= 90);
}

TEST_CASE("coasting: the locked ID is kept through a brief gap (prediction reported), lost after coast_max_s") {
  SelectParams p = scene_params();
  p.coast_max_s = 0.5f;
  TrackSelector sel;
  REQUIRE(sel.init(p) == SelectStatus::kOk);
  TrackList tl;
  std::int64_t t = 0;
  auto good_step = [&](float x7) {
    t += kDtNs;
    tl.tracks.clear();
    tl.tracks.push_back(track_at(7, {x7, 60}));
    tl.tracks.push_back(track_at(8, {110, 60}));
    return sel.step(tl, nullptr, {}, t);
  };
  // Track 7 coasts (not good, no measurement for i frames); track 8, good, is right there.
  auto coast_step = [&](int i) -> const Selection& {
    t += kDtNs;
    tl.tracks.clear();
    TrackReport a = track_at(7, {80.0f + static_cast<float>(i), 60});
    a.good = false;
    a.since_update_s = static_cast<float>(i) * 1e-9f * static_cast<float>(kDtNs);
    tl.tracks.push_back(a);
    tl.tracks.push_back(track_at(8, {110, 60}));
    return sel.step(tl, nullptr, {}, t);
  };
  for (int i = 0; i < 10; ++i) good_step(80);
  REQUIRE(sel.selection().state == SelectState::kLocked);
  REQUIRE(sel.selection().selected_id == 7u);
  // A 0.33 s gap: locked on 7 throughout, the coasted prediction reported.
  for (int i = 1; i <= 10; ++i) {
    const Selection& s = coast_step(i);
    REQUIRE(s.state == SelectState::kLocked);
    REQUIRE(s.has_target);
    REQUIRE(s.coasting);
    REQUIRE(s.selected_id == 7u);
    REQUIRE(s.target.id == 7u);
    REQUIRE(s.target.pos.x() == Approx((80.0f + static_cast<float>(i) - kCx) / kF));
  }
  {
    const Selection& s = good_step(91);
    CHECK(s.state == SelectState::kLocked);
    CHECK(s.selected_id == 7u);
    CHECK_FALSE(s.coasting);
    CHECK(s.reacquisitions == 0u);  // never lost
  }
  // A 0.8 s gap: coasting up to coast_max_s, then no longer following 7.
  for (int i = 1; i <= 24; ++i) {
    const float age = static_cast<float>(i) * 1e-9f * static_cast<float>(kDtNs);
    const Selection& s = coast_step(i);
    if (age <= p.coast_max_s) {
      REQUIRE(s.state == SelectState::kLocked);
      REQUIRE(s.coasting);
      REQUIRE(s.target.id == 7u);
    } else {
      REQUIRE_FALSE(s.coasting);
      REQUIRE_FALSE((s.has_target && s.target.id == 7u));
    }
  }
  CHECK(sel.selection().switches == 0u);
  // coast_max_s 0: not good means lost at once (the previous behaviour).
  SelectParams p0 = scene_params();
  p0.coast_max_s = 0.0f;
  TrackSelector s0;
  REQUIRE(s0.init(p0) == SelectStatus::kOk);
  for (int i = 0; i < 5; ++i) {
    t += kDtNs;
    tl.tracks.clear();
    tl.tracks.push_back(track_at(7, {80, 60}));
    s0.step(tl, nullptr, {}, t);
  }
  REQUIRE(s0.selection().state == SelectState::kLocked);
  t += kDtNs;
  tl.tracks.clear();
  TrackReport a = track_at(7, {80, 60});
  a.good = false;
  a.since_update_s = 0.01f;
  tl.tracks.push_back(a);
  CHECK_FALSE(s0.step(tl, nullptr, {}, t).has_target);
  p0.coast_max_s = -1.0f;
  CHECK(TrackSelector().init(p0) == SelectStatus::kInvalidArgument);
}
