#include "algo/target/designated_target.h"

#include <algorithm>
#include <cmath>

#include "algo/mtt/frame_transform.h"

namespace kestrel::algo::target {

namespace {
constexpr float kMinBoxPx = 5.0f;  // smaller boxes hold too little texture to be matched
}  // namespace

bool DesignatedTarget::init(const TargetParams& p, const CameraModel& cam) {
  init_ = false;
  if (!(p.min_score > -1.0f && p.min_score < 1.0f && p.reacquire_score >= p.min_score && p.reacquire_score < 1.0f &&
        p.reacquire_frames >= 1 && p.radius_box > 0.0f && std::isfinite(p.radius_box) && p.min_radius_px >= 1.0f &&
        std::isfinite(p.min_radius_px) && p.lost_growth >= 0.0f && std::isfinite(p.lost_growth) &&
        p.max_radius_box >= p.radius_box && std::isfinite(p.max_radius_box) && p.wide_period >= 1 && p.sigma_px > 0.0f &&
        std::isfinite(p.sigma_px) && p.lost_timeout_s >= 0.0f && std::isfinite(p.lost_timeout_s) && p.point_radius >= 0.0f &&
        std::isfinite(p.point_radius) && p.max_candidates >= 0 && p.max_size_ratio >= 1.0f && std::isfinite(p.max_size_ratio) &&
        p.size_alpha >= 0.0f && p.size_alpha <= 1.0f &&
        cam.valid()))
    return false;
  if (!model_.init(p.model)) return false;
  p_ = p;
  cam_ = cam;
  reset();
  init_ = true;
  return true;
}

void DesignatedTarget::reset() {
  model_.stop();
  st_ = TargetStatus{};
  have_meas_ = false;
  found_ = ModelMatch{};
  found_frames_ = 0;
  vel_n_.setZero();
  last_t_ns_ = 0;
}

PxRect DesignatedTarget::to_px(const Box& b) const {
  const Eigen::Vector2d c = cam_.project(b.center().cast<double>());
  const auto& k = cam_.intrinsics();
  return PxRect{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(b.width() * k.fx),
                static_cast<float>(b.height() * k.fy)};
}

Box DesignatedTarget::to_box(const PxRect& r) const {
  Eigen::Vector2d n;
  if (cam_.unproject({r.cx, r.cy}, n) != CameraStatus::kOk) n = {(r.cx - cam_.intrinsics().cx) / cam_.intrinsics().fx, (r.cy - cam_.intrinsics().cy) / cam_.intrinsics().fy};
  const float hw = 0.5f * r.w / static_cast<float>(cam_.intrinsics().fx), hh = 0.5f * r.h / static_cast<float>(cam_.intrinsics().fy);
  return Box{static_cast<float>(n.x()) - hw, static_cast<float>(n.y()) - hh, static_cast<float>(n.x()) + hw, static_cast<float>(n.y()) + hh};
}

Measurement DesignatedTarget::measurement(const PxRect& r, float score) const {
  Measurement m;
  m.box = to_box(r);
  m.pos = m.box.center();
  // A weaker match is less certain: sigma grows to 3x at the keep threshold.
  const float q = std::clamp((1.0f - score) / std::max(1e-3f, 1.0f - p_.min_score), 0.0f, 1.0f);
  const float s = p_.sigma_px * (1.0f + 2.0f * q) / static_cast<float>(cam_.intrinsics().fx);
  m.cov = Eigen::Matrix2f::Identity() * (s * s);
  m.support = 1;
  return m;
}

float DesignatedTarget::radius(const PxRect& r) const {
  const float side = std::max(r.w, r.h);
  float rad = std::max(p_.min_radius_px, p_.radius_box * side);
  if (st_.state == TargetState::kLost)
    rad = std::min(rad * (1.0f + p_.lost_growth * static_cast<float>(st_.lost_frames)), std::max(p_.min_radius_px, p_.max_radius_box * side));
  return rad;
}

bool DesignatedTarget::start(const cv::Mat& img, const PxRect& r, std::int64_t t_ns) {
  if (!model_.start(img, r)) return false;
  st_ = TargetStatus{};
  st_.state = TargetState::kTracking;
  last_ = r;
  ref_w_ = r.w;
  ref_h_ = r.h;
  vel_n_.setZero();
  found_frames_ = 0;
  last_t_ns_ = t_ns;
  return true;
}

const Measurement* DesignatedTarget::measure(const cv::Mat& img, const FrameMotion& motion, const TrackList& prev,
                                             std::int64_t t_ns) {
  have_meas_ = false;
  st_.measured = false;
  st_.score = 0.0f;
  found_.found = false;
  if (!init_ || !p_.enabled || st_.state == TargetState::kIdle || !model_.active()) return nullptr;
  const double dt = last_t_ns_ > 0 && t_ns > last_t_ns_ ? 1e-9 * static_cast<double>(t_ns - last_t_ns_) : 0.0;
  last_t_ns_ = t_ns;
  // The target in the previous frame: its track, else where it was last seen.
  Box b = to_box(last_);
  for (const TrackReport& t : prev.tracks)
    if (st_.id != 0 && t.id == st_.id) {
      const Eigen::Vector2f c = b.center();
      const Eigen::Vector2f sh = t.pos - c;  // the track's position with the model's size
      b = Box{b.x0 + sh.x(), b.y0 + sh.y(), b.x1 + sh.x(), b.y1 + sh.y()};
      if (t.vel.allFinite()) vel_n_ = t.vel;
    }
  // Its own motion (while it is being followed or just lost), then the ground's (H).
  const float mv = st_.state == TargetState::kTracking || st_.lost_frames < 10 ? static_cast<float>(dt) : 0.0f;
  b = Box{b.x0 + vel_n_.x() * mv, b.y0 + vel_n_.y() * mv, b.x1 + vel_n_.x() * mv, b.y1 + vel_n_.y() * mv};
  // The ground's motion: the centre through H. The size is the model's own (its scale search):
  // the bounding box of the moved corners grows with every rotation of the view, and a small
  // bias in H's local scale compounds frame after frame.
  PxRect pred = to_px(b);
  if (motion.valid && mtt::homography_usable(motion.H)) {
    const Eigen::Matrix3d H = motion.H / motion.H(2, 2);
    const mtt::Vec2 c(b.center().x(), b.center().y());
    mtt::Vec2 q;
    if (mtt::transform_point(H, c, q)) {
      const Eigen::Vector2d px = cam_.project(q);
      pred.cx = static_cast<float>(px.x());
      pred.cy = static_cast<float>(px.y());
    }
  }
  const auto fit_size = [&](PxRect& r) {
    const float ratio = st_.state == TargetState::kLost ? 2.0f * p_.max_size_ratio : p_.max_size_ratio;
    const float lo = 1.0f / ratio, hi = ratio;
    const float f = std::clamp(r.h / std::max(ref_h_, 1e-3f), lo, hi);
    r.w = std::max(kMinBoxPx, ref_w_ * f);
    r.h = std::max(kMinBoxPx, ref_h_ * f);
  };
  fit_size(pred);
  const bool lost = st_.state == TargetState::kLost;
  const bool wide = lost && (st_.lost_frames % p_.wide_period) == 0;
  ModelMatch m = model_.search(img, pred, radius(pred), wide);
  // A match whose centre is off the image is none.
  if (m.found && !(m.box.cx >= 0.0f && m.box.cy >= 0.0f && m.box.cx < static_cast<float>(img.cols) &&
                   m.box.cy < static_cast<float>(img.rows)))
    m.found = false;
  if (m.found) fit_size(m.box);
  if (m.found && m.raw >= p_.min_score) {
    ref_w_ += p_.size_alpha * (m.box.w - ref_w_);
    ref_h_ += p_.size_alpha * (m.box.h - ref_h_);
  }
  st_.score = m.found ? m.raw : 0.0f;
  const bool short_gap = lost && !wide && st_.lost_frames <= p_.short_gap_frames && st_.id != 0;
  const float stored = m.found ? model_.stored_score(img, m.box) : -1.0f;
  if ((!lost || short_gap) && m.found && m.raw >= p_.min_score) {
    meas_ = measurement(m.box, m.raw);
    have_meas_ = true;
    if (stored >= p_.stored_min_score) model_.learn(img, m.box, m.raw);
    last_ = m.box;
  } else if (lost && m.found && m.raw >= p_.reacquire_score && stored >= p_.stored_min_score) {
    const bool same = found_frames_ > 0 && std::hypot(m.box.cx - found_.box.cx, m.box.cy - found_.box.cy) <= radius(m.box);
    found_frames_ = same ? found_frames_ + 1 : 1;
    found_ = m;
    last_ = m.box;
    if (found_frames_ >= p_.reacquire_frames) {
      meas_ = measurement(m.box, m.raw);
      have_meas_ = true;
    }
  } else {
    if (!lost) {
      st_.state = TargetState::kLost;
      st_.lost_frames = 0;
      lost_since_ns_ = t_ns;
    }
    found_frames_ = 0;
    last_ = pred;
  }
  if (st_.state == TargetState::kLost) ++st_.lost_frames;
  if (have_meas_ && lost) {  // re-found by its own search
    st_.state = TargetState::kTracking;
    st_.lost_frames = 0;
    ++st_.reacquisitions;
  }
  st_.measured = have_meas_ && st_.id != 0;
  return have_meas_ && st_.id != 0 ? &meas_ : nullptr;
}

SelectCommand DesignatedTarget::after_step(const cv::Mat& img, mtt::Tracker& tracker, TrackList& tracks,
                                           const SelectCommand& cmd, std::int64_t t_ns) {
  SelectCommand out = cmd;
  const auto select = [&](std::uint32_t id) {
    SelectCommand c;
    c.kind = SelectCommand::Kind::kSelectId;
    c.id = id;
    c.policy = SelectPolicy::kUserId;
    return c;
  };
  const auto nearest_good = [&](const Eigen::Vector2f& p, float within) -> const TrackReport* {
    const TrackReport* best = nullptr;
    float d_best = within;
    for (const TrackReport& t : tracks.tracks) {
      if (!t.good || t.id == 0 || !t.pos.allFinite()) continue;
      const bool inside = p.x() >= t.box.x0 && p.x() <= t.box.x1 && p.y() >= t.box.y0 && p.y() <= t.box.y1;
      const float d = inside ? 0.0f : (t.pos - p).norm();
      if (d <= d_best) {
        d_best = d;
        best = &t;
      }
    }
    return best;
  };
  const bool on = init_ && p_.enabled;
  switch (cmd.kind) {
    case SelectCommand::Kind::kSelectBox: {
      out = SelectCommand{};
      if (on && start(img, to_px(cmd.box), t_ns)) {
        const std::uint32_t id = tracker.designate(measurement(last_, 1.0f), t_ns, tracks);
        st_.id = id;
        if (id != 0) out = select(id);
      } else if (const TrackReport* t = nearest_good(cmd.box.center(), p_.point_radius)) {
        out = select(t->id);  // no model: the track at the box
      }
      break;
    }
    case SelectCommand::Kind::kSelectPoint: {
      out = SelectCommand{};
      if (const TrackReport* t = nearest_good(cmd.box.center(), p_.point_radius)) {
        out = select(t->id);
        if (on && start(img, to_px(t->box), t_ns) && tracker.set_designated(t->id)) st_.id = t->id;
      }
      break;
    }
    case SelectCommand::Kind::kSelectId: {
      if (!on) break;
      for (const TrackReport& t : tracks.tracks)
        if (t.id == cmd.id && t.id != 0 && start(img, to_px(t.box), t_ns) && tracker.set_designated(t.id)) st_.id = t.id;
      break;
    }
    case SelectCommand::Kind::kClear:
      reset();
      tracker.clear_designated();
      break;
    default: break;
  }
  if (!on || st_.state == TargetState::kIdle || cmd.kind == SelectCommand::Kind::kSelectBox ||
      cmd.kind == SelectCommand::Kind::kSelectPoint)
    return out;

  if (st_.id != 0 && tracker.designated_id() != st_.id) st_.id = 0;  // its track is gone
  if (st_.state == TargetState::kLost && 1e-9f * static_cast<float>(t_ns - lost_since_ns_) > p_.lost_timeout_s) {
    reset();
    tracker.clear_designated();
    return out;
  }
  // Tracking (or just re-found) without a track: a new designated track at the match.
  if (have_meas_ && st_.id == 0) {
    const std::uint32_t id = tracker.designate(meas_, t_ns, tracks);
    if (id != 0) {
      st_.id = id;
      return select(id);
    }
  }
  // Lost: a motion track the model matches takes the designation.
  if (st_.state == TargetState::kLost) {
    const TrackReport* best = nullptr;
    ModelMatch bm;
    // The nearest max_candidates good tracks to where the target was last predicted.
    const TrackReport* cand[kMaxTracks];
    int nc = 0;
    const auto dist = [&](const TrackReport& t) {
      const Eigen::Vector2d c = cam_.project(t.pos.cast<double>());
      return std::hypot(static_cast<float>(c.x()) - last_.cx, static_cast<float>(c.y()) - last_.cy);
    };
    for (const TrackReport& t : tracks.tracks) {
      if (!t.good || t.id == 0 || t.id == st_.id || !t.pos.allFinite() || nc >= static_cast<int>(kMaxTracks)) continue;
      int k = nc++;
      while (k > 0 && dist(*cand[k - 1]) > dist(t)) {
        cand[k] = cand[k - 1];
        --k;
      }
      cand[k] = &t;
    }
    for (int i = 0; i < std::min(nc, p_.max_candidates); ++i) {
      const TrackReport& t = *cand[i];
      const Eigen::Vector2d c = cam_.project(t.pos.cast<double>());
      const PxRect at{static_cast<float>(c.x()), static_cast<float>(c.y()), last_.w, last_.h};
      const ModelMatch m = model_.search(img, at, std::max(p_.min_radius_px, p_.radius_box * std::max(at.w, at.h)), false);
      if (m.found && m.raw >= p_.reacquire_score && (!bm.found || m.score > bm.score) &&
          model_.stored_score(img, m.box) >= p_.stored_min_score) {
        bm = m;
        best = &t;
      }
    }
    if (best != nullptr && tracker.set_designated(best->id)) {
      st_.id = best->id;
      st_.state = TargetState::kTracking;
      st_.lost_frames = 0;
      ++st_.reacquisitions;
      last_ = bm.box;
      return select(best->id);
    }
  }
  if (st_.id != 0 && (cmd.kind == SelectCommand::Kind::kNone)) {
    // Keep the selector on the designated track (a re-acquisition by the selector's own
    // histogram re-identification would follow another).
    out = select(st_.id);
  }
  return out;
}

}  // namespace kestrel::algo::target
