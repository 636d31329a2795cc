// Stopped-target check: is the followed target standing still where it stopped producing
// moving-feature measurements, or has it gone (occluded, out of view)?
//
// The front end only measures targets that move against the ground: a car that stops gives no
// measurement, and its track would coast on its last velocity and time out. While the track is
// measured, this module remembers which KLT features (by ID) were labelled moving inside the
// track's box (box_margin around it), while they stay tracked: the target's own features. Once the track has gone min_gap_s without a
// measurement it looks those features up in the current frame. A stopped target keeps them (KLT
// still tracks them; they now move with the ground, so no measurement); an occluded one loses
// them (the tracker fails on the occluder) and so does one that left the image. If at least
// min_members of them, and alive_frac of the set, are still tracked and none is labelled moving,
// the target is stopped where they are: their centroid now, plus the offset the track had from
// their centroid when they were taken. The caller then holds the track there
// (mtt::Tracker::hold_stationary). The check repeats every frame of the hold; too few features
// left, or max_hold_s, ends it, and the next measurement (the target drives off) ends it too.
// Capacity: kStationaryMembers feature IDs; nothing is allocated.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "algo/types/types.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo {

constexpr std::size_t kStationaryMembers = 64;

enum class StationaryStatus : std::uint8_t {
  kOff = 0,    // disabled
  kNoTarget,   // no followed track in the list (features forgotten)
  kMeasured,   // the track was measured this frame: its features noted
  kWaiting,    // missed for less than min_gap_s
  kNoFeatures, // missed, but fewer than min_members features were noted
  kNoLabels,   // the front end labelled nothing this frame (no homography): no decision
  kTooFast,    // it was measured moving faster than max_speed: it did not stop, it went
  kMoving,     // some of its features are labelled moving: not stopped
  kGone,       // too few of its features are still tracked (occluded, out of view)
  kStopped,    // stopped: hold the track at `pos`
  kExpired,    // held for max_hold_s: released
};
const char* to_string(StationaryStatus s);

struct StationaryParams {
  bool enabled = true;
  float min_gap_s = 0.2f;      // no measurement for this long before the first decision
  int min_members = 6;         // features needed (noted, and still tracked)
  // Part of the noted features still tracked. KLT keeps nearly all the features of a target
  // that stands still; a target that goes under an occluder loses many of them, and the few that
  // survive slid onto the occluder's edge, which stands still too.
  float alive_frac = 0.7f;
  float box_margin = 0.25f;    // features within the track's box grown by this part of its size
  // A target that stops slows down first, and its measurements end as it falls below the front
  // end's threshold; one that goes (occluded, or moving where the front end labels it parallax)
  // ends them at speed. Not held if its last measured speed was above this (ground-relative,
  // normalized units per second; 3 m/s at 21 m is about 0.1-0.16).
  float max_speed = 0.09f;
  float max_hold_s = 30.0f;    // longest hold of one stop
};

// The YAML keys of section `stationary` (rtos_shim/containers/param_table.h).
inline constexpr rt::ParamDef kStationaryParamTable[] = {
    rt::param<StationaryParams>("enabled", [](StationaryParams& p) -> auto& { return p.enabled; },
        "hold a followed target that stops where its own KLT features (noted while it moved) still are"),
    rt::param<StationaryParams>("min_gap_s", [](StationaryParams& p) -> auto& { return p.min_gap_s; }, 0.01, 10, "s",
        "no measurement this long before the first decision"),
    rt::param<StationaryParams>("min_members", [](StationaryParams& p) -> auto& { return p.min_members; }, 1, static_cast<double>(kStationaryMembers), "",
        "noted features still tracked that a hold needs"),
    rt::param<StationaryParams>("alive_frac", [](StationaryParams& p) -> auto& { return p.alive_frac; }, 0.01, 1, "",
        "part of the noted features still tracked"),
    rt::param<StationaryParams>("box_margin", [](StationaryParams& p) -> auto& { return p.box_margin; }, 0, 10, "",
        "features within the track box grown by this part of its size"),
    rt::param<StationaryParams>("max_speed", [](StationaryParams& p) -> auto& { return p.max_speed; }, 1e-3, 100, "1/s",
        "not held if last measured faster than this, normalized units per second (a stopping target slows first)"),
    rt::param<StationaryParams>("max_hold_s", [](StationaryParams& p) -> auto& { return p.max_hold_s; }, 0.1, 3600, "s",
        "longest hold of one stop"),
};

struct StationaryResult {
  StationaryStatus status = StationaryStatus::kOff;
  std::uint32_t id = 0;                           // the track checked
  int noted = 0, alive = 0;                       // its features: noted, still tracked
  Eigen::Vector2f pos = Eigen::Vector2f::Zero();  // kStopped: where to hold it (normalized)
  float held_s = 0;                               // kStopped: time held so far
};

class StationaryCheck {
 public:
  // false if a parameter is out of range.
  bool init(const StationaryParams& p);
  void reset();
  bool enabled() const { return init_ && p_.enabled; }
  // After the tracker's step on frame k: the frame's tracked features, the track list and the
  // followed track's ID (0: none).
  // labels_valid false: the front end labelled nothing (features' `moving` means nothing).
  StationaryResult step(std::span<const FeatureObs> features, bool labels_valid, const TrackList& tracks,
                        std::uint32_t id, std::int64_t t_ns);

 private:
  bool is_member(std::uint32_t id) const;
  // The noted features tracked in this frame: their number, centroid and how many move.
  int members_now(std::span<const FeatureObs> features, Eigen::Vector2f& centroid, int& moving) const;

  StationaryParams p_;
  bool init_ = false;
  bool holding_ = false;
  std::uint32_t id_ = 0;
  std::int64_t hold_since_ns_ = 0;
  std::array<std::uint32_t, kStationaryMembers> members_{};
  std::size_t n_members_ = 0;
  Eigen::Vector2f offset_ = Eigen::Vector2f::Zero();  // track position - members' centroid, when noted
  float last_speed_ = 0;                              // the track's speed when last measured
};

}  // namespace kestrel::algo
