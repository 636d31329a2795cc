#include "algo/stationary/stationary_check.h"

#include <algorithm>
#include <cmath>

namespace kestrel::algo {

const char* to_string(StationaryStatus s) {
  switch (s) {
    case StationaryStatus::kOff: return "off";
    case StationaryStatus::kNoTarget: return "no target";
    case StationaryStatus::kMeasured: return "measured";
    case StationaryStatus::kWaiting: return "waiting";
    case StationaryStatus::kNoFeatures: return "no features";
    case StationaryStatus::kNoLabels: return "no labels";
    case StationaryStatus::kTooFast: return "too fast";
    case StationaryStatus::kMoving: return "moving";
    case StationaryStatus::kGone: return "gone";
    case StationaryStatus::kStopped: return "stopped";
    case StationaryStatus::kExpired: return "expired";
  }
  return "?";
}

bool StationaryCheck::init(const StationaryParams& p) {
  init_ = false;
  if (!(std::isfinite(p.min_gap_s) && p.min_gap_s > 0.0f) || p.min_members < 1 ||
      p.min_members > static_cast<int>(kStationaryMembers) || !(p.alive_frac > 0.0f && p.alive_frac <= 1.0f) ||
      !(std::isfinite(p.box_margin) && p.box_margin >= 0.0f) || !(std::isfinite(p.max_speed) && p.max_speed > 0.0f) || !(std::isfinite(p.max_hold_s) && p.max_hold_s > 0.0f))
    return false;
  p_ = p;
  reset();
  init_ = true;
  return true;
}

void StationaryCheck::reset() {
  holding_ = false;
  id_ = 0;
  n_members_ = 0;
  offset_.setZero();
  last_speed_ = 0;
}

bool StationaryCheck::is_member(std::uint32_t id) const {
  for (std::size_t i = 0; i < n_members_; ++i)
    if (members_[i] == id) return true;
  return false;
}

int StationaryCheck::members_now(std::span<const FeatureObs> features, Eigen::Vector2f& centroid, int& moving) const {
  int n = 0;
  moving = 0;
  centroid.setZero();
  for (const FeatureObs& f : features) {
    if (!f.pos.allFinite() || !is_member(f.id)) continue;
    ++n;
    if (f.moving) ++moving;
    centroid += f.pos;
  }
  if (n > 0) centroid /= static_cast<float>(n);
  return n;
}

StationaryResult StationaryCheck::step(std::span<const FeatureObs> features, bool labels_valid, const TrackList& tracks,
                                       std::uint32_t id, std::int64_t t_ns) {
  StationaryResult r;
  r.id = id;
  if (!init_ || !p_.enabled) return r;
  const TrackReport* tr = nullptr;
  for (const TrackReport& t : tracks.tracks)
    if (id != 0 && t.id == id) tr = &t;
  if (tr == nullptr || !tr->pos.allFinite()) {
    reset();
    r.status = StationaryStatus::kNoTarget;
    return r;
  }
  if (id != id_) reset();
  id_ = id;
  if (tr->since_update_s <= 1e-6f) {
    // Measured this frame. The noted set: the features still tracked of those noted before (a
    // lost one never comes back: IDs are not reused), then the moving ones in its box now, up to
    // kStationaryMembers (the newest replace the oldest). The last frames before a stop have few
    // moving features, and some of them on the ground at the target's edges; the ones noted
    // while it drove are the target's own.
    holding_ = false;
    r.status = StationaryStatus::kMeasured;
    last_speed_ = tr->vel.allFinite() ? tr->vel.norm() : 1e9f;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_members_; ++i) {
      bool alive = false;
      for (const FeatureObs& f : features) alive = alive || f.id == members_[i];
      if (alive) members_[kept++] = members_[i];
    }
    n_members_ = kept;
    const Box& b = tr->box;
    if (std::isfinite(b.x0) && std::isfinite(b.x1) && std::isfinite(b.y0) && std::isfinite(b.y1)) {
      const float mx = p_.box_margin * (b.x1 - b.x0), my = p_.box_margin * (b.y1 - b.y0);
      for (const FeatureObs& f : features) {
        if (!f.moving || !f.pos.allFinite() || f.pos.x() < b.x0 - mx || f.pos.x() > b.x1 + mx ||
            f.pos.y() < b.y0 - my || f.pos.y() > b.y1 + my)
          continue;
        if (is_member(f.id)) continue;
        if (n_members_ == kStationaryMembers) {
          for (std::size_t i = 1; i < n_members_; ++i) members_[i - 1] = members_[i];
          --n_members_;
        }
        members_[n_members_++] = f.id;
      }
    }
    // The track's offset from the noted features' centroid, to hold it where it was.
    Eigen::Vector2f c;
    int moving = 0;
    offset_ = members_now(features, c, moving) > 0 ? Eigen::Vector2f(tr->pos - c) : Eigen::Vector2f::Zero();
    r.noted = static_cast<int>(n_members_);
    return r;
  }
  r.noted = static_cast<int>(n_members_);
  if (static_cast<int>(n_members_) < p_.min_members) {
    holding_ = false;
    r.status = StationaryStatus::kNoFeatures;
    return r;
  }
  if (!holding_ && tr->since_update_s < p_.min_gap_s) {
    r.status = StationaryStatus::kWaiting;
    return r;
  }
  if (!holding_ && !(last_speed_ <= p_.max_speed)) {
    r.status = StationaryStatus::kTooFast;
    return r;
  }
  if (!labels_valid) {  // a hold resumes on the next labelled frame (within good_max_coast_s)
    r.status = StationaryStatus::kNoLabels;
    return r;
  }
  if (holding_ && static_cast<double>(t_ns - hold_since_ns_) * 1e-9 > p_.max_hold_s) {
    holding_ = false;
    n_members_ = 0;
    r.status = StationaryStatus::kExpired;
    return r;
  }
  // The noted set only changes on measured frames, so n_members_ is still the set at the loss.
  Eigen::Vector2f c;
  int moving = 0;
  const int alive = members_now(features, c, moving);
  r.alive = alive;
  if (alive < p_.min_members || static_cast<float>(alive) < p_.alive_frac * static_cast<float>(n_members_)) {
    holding_ = false;
    r.status = StationaryStatus::kGone;
    return r;
  }
  if (moving > 0) {
    holding_ = false;
    r.status = StationaryStatus::kMoving;
    return r;
  }
  if (!holding_) hold_since_ns_ = t_ns;
  holding_ = true;
  r.status = StationaryStatus::kStopped;
  r.pos = c + offset_;
  r.held_s = static_cast<float>(static_cast<double>(t_ns - hold_since_ns_) * 1e-9);
  return r;
}

}  // namespace kestrel::algo
