// Stopped-target check (algo/stationary) and mtt::Tracker::hold_stationary: a followed target
// that stops producing measurements is held where its own features are while they are still
// tracked and static; it is let go when they are lost (occlusion), when one of them moves, after
// max_hold_s, or when it is measured again. Bad parameters are refused; the loop allocates
// nothing (allocation guard armed, no Catch2 macro inside).
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>
#include <limits>

#include "algo/mtt/tracker.h"
#include "algo/stationary/stationary_check.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;

namespace {

constexpr std::int64_t kDt = 33'333'333;

// A target whose n features sit on a 4 x 4 grid about `c` (normalized), plus ground features.
struct Scene {
  std::array<FeatureObs, 64> f{};
  std::size_t n = 0;
  void build(const Eigen::Vector2f& c, bool target_moving, int target_feats, std::uint32_t first_id = 100) {
    n = 0;
    for (int i = 0; i < target_feats; ++i) {
      FeatureObs& o = f[n++];
      o.id = first_id + static_cast<std::uint32_t>(i);
      o.pos = c + Eigen::Vector2f(0.01f * static_cast<float>(i % 4) - 0.015f, 0.01f * static_cast<float>(i / 4) - 0.015f);
      o.moving = target_moving;
    }
    for (int i = 0; i < 20; ++i) {  // ground, never moving
      FeatureObs& o = f[n++];
      o.id = 1 + static_cast<std::uint32_t>(i);
      o.pos = Eigen::Vector2f(-0.5f + 0.05f * static_cast<float>(i), 0.4f);
      o.moving = false;
    }
  }
  std::span<const FeatureObs> view() const { return {f.data(), n}; }
};

TrackList one_track(std::uint32_t id, const Eigen::Vector2f& pos, float since_update_s) {
  TrackList l;
  TrackReport* r = l.tracks.append();
  r->id = id;
  r->good = true;
  r->pos = pos;
  r->box = Box{pos.x() - 0.02f, pos.y() - 0.02f, pos.x() + 0.02f, pos.y() + 0.02f};
  r->since_update_s = since_update_s;
  return l;
}

}  // namespace

TEST_CASE("stationary: init refuses bad parameters") {
  StationaryCheck c;
  StationaryParams p;
  REQUIRE(c.init(p));
  auto bad = [&](auto set) {
    StationaryParams q;
    set(q);
    return !c.init(q);
  };
  CHECK(bad([](StationaryParams& q) { q.min_gap_s = 0; }));
  CHECK(bad([](StationaryParams& q) { q.min_members = 0; }));
  CHECK(bad([](StationaryParams& q) { q.min_members = static_cast<int>(kStationaryMembers) + 1; }));
  CHECK(bad([](StationaryParams& q) { q.alive_frac = 0; }));
  CHECK(bad([](StationaryParams& q) { q.alive_frac = 1.5f; }));
  CHECK(bad([](StationaryParams& q) { q.box_margin = -1; }));
  CHECK(bad([](StationaryParams& q) { q.max_speed = 0; }));
  CHECK(bad([](StationaryParams& q) { q.max_hold_s = std::numeric_limits<float>::quiet_NaN(); }));
}

TEST_CASE("stationary: a stopped target is held where its features are, and let go") {
  StationaryCheck c;
  StationaryParams p;
  REQUIRE(c.init(p));
  Scene s;
  const Eigen::Vector2f c0(0.1f, 0.2f);
  std::int64_t t = 1'000'000'000;
  // Measured while it moves: its 16 features are noted; the track sits 0.01 off their centroid.
  for (int k = 0; k < 5; ++k, t += kDt) {
    s.build(c0, true, 16);
    const StationaryResult r = c.step(s.view(), true, one_track(3, c0 + Eigen::Vector2f(0.01f, 0), 0), 3, t);
    REQUIRE(r.status == StationaryStatus::kMeasured);
    CHECK(r.noted == 16);
  }
  // It stops: no measurement, its features static. First min_gap_s of waiting.
  s.build(c0, false, 16);
  StationaryResult r = c.step(s.view(), true, one_track(3, c0, 0.1f), 3, t);
  CHECK(r.status == StationaryStatus::kWaiting);
  t += kDt;
  r = c.step(s.view(), true, one_track(3, c0 + Eigen::Vector2f(0.05f, 0), 0.25f), 3, t);  // the track coasted on
  REQUIRE(r.status == StationaryStatus::kStopped);
  CHECK(r.alive == 16);
  CHECK((r.pos - (c0 + Eigen::Vector2f(0.01f, 0))).norm() < 1e-5f);  // its features' place + offset
  // The camera moves: the features move in the image; the held position goes with them.
  t += kDt;
  const Eigen::Vector2f c1 = c0 + Eigen::Vector2f(-0.03f, 0.02f);
  s.build(c1, false, 16);
  r = c.step(s.view(), true, one_track(3, r.pos, 0.3f), 3, t);
  REQUIRE(r.status == StationaryStatus::kStopped);
  CHECK((r.pos - (c1 + Eigen::Vector2f(0.01f, 0))).norm() < 1e-5f);
  CHECK(r.held_s > 0.0f);

  SECTION("occluded: its features are lost") {
    t += kDt;
    s.build(c1, false, 5);  // 5 of 16 left (< min_members 6)
    r = c.step(s.view(), true, one_track(3, c1, 0.35f), 3, t);
    CHECK(r.status == StationaryStatus::kGone);
    s.build(c1, false, 7);  // 7 of 16: above min_members, below alive_frac 0.5
    r = c.step(s.view(), true, one_track(3, c1, 0.4f), 3, t + kDt);
    CHECK(r.status == StationaryStatus::kGone);
  }
  SECTION("one of its features moves: not stopped") {
    t += kDt;
    s.build(c1, false, 16);
    s.f[3].moving = true;
    r = c.step(s.view(), true, one_track(3, c1, 0.35f), 3, t);
    CHECK(r.status == StationaryStatus::kMoving);
  }
  SECTION("held for max_hold_s: released") {
    t += static_cast<std::int64_t>((p.max_hold_s + 0.1) * 1e9);
    r = c.step(s.view(), true, one_track(3, c1, p.max_hold_s + 0.4f), 3, t);
    CHECK(r.status == StationaryStatus::kExpired);
    r = c.step(s.view(), true, one_track(3, c1, p.max_hold_s + 0.5f), 3, t + kDt);
    CHECK(r.status == StationaryStatus::kNoFeatures);  // forgotten, not held again
  }
  SECTION("measured again: the hold ends") {
    t += kDt;
    s.build(c1 + Eigen::Vector2f(0.01f, 0), true, 16);
    r = c.step(s.view(), true, one_track(3, c1, 0), 3, t);
    CHECK(r.status == StationaryStatus::kMeasured);
  }
  SECTION("another target followed, or none: nothing is carried over") {
    r = c.step(s.view(), true, one_track(4, c1, 0.4f), 4, t + kDt);
    CHECK(r.status == StationaryStatus::kNoFeatures);
    r = c.step(s.view(), true, one_track(3, c1, 0.4f), 0, t + 2 * kDt);
    CHECK(r.status == StationaryStatus::kNoTarget);
  }
}

TEST_CASE("stationary: the features noted while it drove count, not the last frame's few") {
  StationaryCheck c;
  REQUIRE(c.init(StationaryParams{}));
  Scene s;
  const Eigen::Vector2f c0(0.0f, 0.0f);
  std::int64_t t = 1'000'000'000;
  s.build(c0, true, 16);
  (void)c.step(s.view(), true, one_track(7, c0, 0), 7, t);
  // Slowing down: only 3 of them still labelled moving, but all 16 tracked.
  t += kDt;
  s.build(c0, false, 16);
  for (int i = 0; i < 3; ++i) s.f[static_cast<std::size_t>(i)].moving = true;
  StationaryResult r = c.step(s.view(), true, one_track(7, c0, 0), 7, t);
  CHECK(r.noted == 16);
  // A feature lost while measured is dropped from the set for good.
  t += kDt;
  s.build(c0, false, 16);
  s.f[15].id = 999;  // feature 115 gone, a new one (not moving) in its place
  r = c.step(s.view(), true, one_track(7, c0, 0), 7, t);
  CHECK(r.noted == 15);
  t += 8 * kDt;
  r = c.step(s.view(), true, one_track(7, c0, 0.3f), 7, t);
  CHECK(r.status == StationaryStatus::kStopped);
  CHECK(r.alive == 15);
}

TEST_CASE("stationary: a target with too few features is never held") {
  StationaryCheck c;
  REQUIRE(c.init(StationaryParams{}));
  Scene s;
  s.build(Eigen::Vector2f(0.2f, 0.1f), true, 4);
  (void)c.step(s.view(), true, one_track(2, Eigen::Vector2f(0.2f, 0.1f), 0), 2, 1'000'000'000);
  s.build(Eigen::Vector2f(0.2f, 0.1f), false, 4);
  const StationaryResult r = c.step(s.view(), true, one_track(2, Eigen::Vector2f(0.2f, 0.1f), 0.5f), 2, 1'500'000'000);
  CHECK(r.status == StationaryStatus::kNoFeatures);
}

TEST_CASE("tracker: hold_stationary keeps a stopped track good at zero velocity; a measurement resumes it") {
  mtt::TrackerParams tp;
  mtt::Tracker tr(tp);
  TrackList out;
  FrameMotion m;
  m.valid = true;
  std::int64_t t = 1'000'000'000;
  // A target moving at 0.05/s, measured for 1 s.
  Eigen::Vector2f p(0.0f, 0.0f);
  auto scan_at = [&](bool with) {
    MeasurementScan s;
    s.t_ns = t;
    if (with) {
      Measurement* z = s.z.append();
      z->pos = p;
      z->cov = Eigen::Matrix2f::Identity() * 1e-5f;
      z->box = Box{p.x() - 0.02f, p.y() - 0.02f, p.x() + 0.02f, p.y() + 0.02f};
    }
    return s;
  };
  for (int k = 0; k < 30; ++k, t += kDt) {
    p.x() = 0.05f * static_cast<float>(k) / 30.0f;
    (void)tr.step(scan_at(true), m, out);
  }
  REQUIRE(out.tracks.size() == 1);
  REQUIRE(out.tracks[0].good);
  const std::uint32_t id = out.tracks[0].id;
  REQUIRE(id != 0);
  CHECK_FALSE(tr.hold_stationary(id + 1, p, out));  // no such track
  CHECK_FALSE(tr.hold_stationary(id, Eigen::Vector2f(NAN, 0), out));
  // It stops for 3 s (> good_max_coast_s and > track_timeout_s): held every frame.
  bool good = true, still = true, flagged = true;
  {
    kestrel::test::AllocGuard g;
    for (int k = 0; k < 90; ++k, t += kDt) {
      (void)tr.step(scan_at(false), m, out);
      if (!tr.hold_stationary(id, p, out)) good = false;
      good = good && out.tracks.size() == 1 && out.tracks[0].good && out.tracks[0].id == id;
      if (!out.tracks.empty()) {
        still = still && out.tracks[0].vel.norm() == 0.0f && (out.tracks[0].pos - p).norm() < 1e-6f;
        flagged = flagged && out.tracks[0].stationary;
      }
    }
    REQUIRE(g.count() == 0);
  }
  CHECK(good);
  CHECK(still);
  CHECK(flagged);
  CHECK(out.tracks[0].since_update_s > 2.9f);  // honest: no measurement for 3 s
  // Drives off: measured again, same ID, not stationary, and it picks up the velocity.
  for (int k = 0; k < 30; ++k, t += kDt) {
    p.x() += 0.05f / 30.0f;
    (void)tr.step(scan_at(true), m, out);
  }
  REQUIRE(out.tracks.size() == 1);
  CHECK(out.tracks[0].id == id);
  CHECK_FALSE(out.tracks[0].stationary);
  CHECK(out.tracks[0].vel.x() > 0.025f);
  // Not held: it coasts out as before (reported not good after good_max_coast_s).
  for (int k = 0; k < 10; ++k, t += kDt) (void)tr.step(scan_at(false), m, out);
  CHECK((out.tracks.empty() || !out.tracks[0].good));
}

TEST_CASE("stationary: not held if it was measured at speed, nor decided on an unlabelled frame") {
  StationaryCheck c;
  StationaryParams p;
  REQUIRE(c.init(p));
  Scene s;
  const Eigen::Vector2f c0(0.0f, 0.1f);
  std::int64_t t = 1'000'000'000;
  TrackList fast = one_track(5, c0, 0);
  fast.tracks[0].vel = Eigen::Vector2f(0.0f, -1.5f * p.max_speed);
  s.build(c0, true, 16);
  (void)c.step(s.view(), true, fast, 5, t);
  s.build(c0, false, 16);
  StationaryResult r = c.step(s.view(), true, one_track(5, c0, 0.3f), 5, t + 9 * kDt);
  CHECK(r.status == StationaryStatus::kTooFast);  // it went at speed: occluded, or labelled parallax
  // Slowed below max_speed before its measurements ended: held, but not on a frame without labels.
  TrackList slow = one_track(5, c0, 0);
  slow.tracks[0].vel = Eigen::Vector2f(0.0f, -0.5f * p.max_speed);
  s.build(c0, true, 16);
  (void)c.step(s.view(), true, slow, 5, t + 10 * kDt);
  s.build(c0, false, 16);
  r = c.step(s.view(), false, one_track(5, c0, 0.3f), 5, t + 19 * kDt);
  CHECK(r.status == StationaryStatus::kNoLabels);
  r = c.step(s.view(), true, one_track(5, c0, 0.33f), 5, t + 20 * kDt);
  CHECK(r.status == StationaryStatus::kStopped);
}
