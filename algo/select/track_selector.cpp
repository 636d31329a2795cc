#include "algo/select/track_selector.h"

#include <cmath>

namespace kestrel::algo {
namespace {

bool boxes_overlap(const Box& a, const Box& b) {
  return std::fmin(a.x1, b.x1) > std::fmax(a.x0, b.x0) && std::fmin(a.y1, b.y1) > std::fmax(a.y0, b.y0);
}

}  // namespace

SelectStatus TrackSelector::init(const SelectParams& p) {
  init_ = false;
  if (!(p.confirm_frames >= 1 && p.coast_max_s >= 0 && std::isfinite(p.coast_max_s) && p.switch_frames >= 1 && p.reid_confirm_frames >= 1 && p.switch_margin >= 0 &&
        p.reid_min_score >= 0 && p.reid_min_score <= 1 && p.reid_margin >= 0 && p.reid_timeout_s >= 0 &&
        p.profile_alpha >= 0 && p.profile_alpha <= 1 && p.profile_init_frames >= 1 && p.center.allFinite()))
    return SelectStatus::kInvalidArgument;
  if (app_.init(p.appearance) != AppearanceStatus::kOk) return SelectStatus::kInvalidArgument;
  p_ = p;
  sel_ = Selection{};
  sel_.policy = p.policy;
  sel_.status = SelectStatus::kOk;
  reset_profile();
  user_id_ = 0;
  rival_id_ = 0;
  rival_frames_ = 0;
  init_ = true;
  return SelectStatus::kOk;
}

void TrackSelector::reset_profile() {
  profile_ = Histogram{};
  profile_n_ = 0;
  sel_.profile_valid = false;
}

int TrackSelector::find(const TrackList& tracks, std::uint32_t id) const {
  if (id == 0) return -1;
  for (std::size_t i = 0; i < tracks.tracks.size(); ++i)
    if (tracks.tracks[i].id == id && candidate(tracks.tracks[i])) return static_cast<int>(i);
  return -1;
}

int TrackSelector::find_coasting(const TrackList& tracks, std::uint32_t id) const {
  if (id == 0) return -1;
  for (std::size_t i = 0; i < tracks.tracks.size(); ++i) {
    const TrackReport& t = tracks.tracks[i];
    if (t.id == id && !t.good && t.pos.allFinite() && t.vel.allFinite() && std::isfinite(t.since_update_s) &&
        t.since_update_s <= p_.coast_max_s)
      return static_cast<int>(i);
  }
  return -1;
}

bool TrackSelector::candidate(const TrackReport& tr) const {
  return tr.good && tr.id != 0 && tr.pos.allFinite() && tr.vel.allFinite();
}

void TrackSelector::lock(const TrackReport& tr, bool new_target, std::int64_t t_ns) {
  if (new_target) reset_profile();
  sel_.state = SelectState::kLocked;
  sel_.selected_id = tr.id;
  sel_.has_target = true;
  sel_.target = tr;
  sel_.candidate_id = 0;
  sel_.candidate_frames = 0;
  sel_.lost_s = 0;
  rival_id_ = 0;
  rival_frames_ = 0;
  (void)t_ns;
}

void TrackSelector::apply(const SelectCommand& cmd, const TrackList& tracks) {
  switch (cmd.kind) {
    case SelectCommand::Kind::kNone:
    case SelectCommand::Kind::kSelectBox:    // resolved to a track ID by the caller (algo/target)
    case SelectCommand::Kind::kSelectPoint: break;
    case SelectCommand::Kind::kSetPolicy: sel_.policy = cmd.policy; break;
    case SelectCommand::Kind::kClear:
      sel_.state = SelectState::kSearching;
      sel_.selected_id = 0;
      sel_.has_target = false;
      sel_.candidate_id = 0;
      sel_.candidate_frames = 0;
      user_id_ = 0;
      reset_profile();
      break;
    case SelectCommand::Kind::kSelectId: {
      sel_.policy = SelectPolicy::kUserId;
      user_id_ = cmd.id;
      if (cmd.id == sel_.selected_id && sel_.state == SelectState::kLocked) break;
      const int i = find(tracks, cmd.id);
      if (i >= 0) {
        ++sel_.switches;
        lock(tracks.tracks[static_cast<std::size_t>(i)], true, tracks.t_ns);
      } else {  // wait for it
        sel_.state = SelectState::kSearching;
        sel_.selected_id = 0;
        sel_.has_target = false;
        reset_profile();
      }
      break;
    }
  }
}

void TrackSelector::update_profile(const TrackList& tracks, int idx, const cv::Mat* frame) {
  sel_.score_valid = false;
  if (!p_.reid_enabled || frame == nullptr) return;
  const TrackReport& tr = tracks.tracks[static_cast<std::size_t>(idx)];
  if (app_.extract(*frame, tr.box, scratch_) != AppearanceStatus::kOk) return;
  if (profile_n_ > 0) {
    sel_.match_score = hist_similarity(scratch_, profile_);
    sel_.score_valid = true;
  }
  // Do not learn from a box that overlaps another track (occlusion, crossing).
  for (std::size_t j = 0; j < tracks.tracks.size(); ++j) {
    if (static_cast<int>(j) == idx || !candidate(tracks.tracks[j])) continue;
    if (boxes_overlap(tr.box, tracks.tracks[j].box)) return;
  }
  if (profile_n_ < p_.profile_init_frames) {
    ++profile_n_;
    hist_blend(profile_, scratch_, 1.0f / static_cast<float>(profile_n_));
  } else if (sel_.match_score >= p_.profile_min_score) {
    hist_blend(profile_, scratch_, p_.profile_alpha);
  }
  sel_.profile_valid = profile_n_ >= p_.profile_init_frames;
}

const Selection& TrackSelector::step(const TrackList& tracks, const cv::Mat* frame, const SelectCommand& cmd,
                                     std::int64_t t_ns) {
  if (!init_) {
    sel_ = Selection{};
    sel_.status = SelectStatus::kNotInitialized;
    sel_.t_ns = t_ns;
    return sel_;
  }
  sel_.status = SelectStatus::kOk;
  sel_.t_ns = t_ns;
  sel_.score_valid = false;
  sel_.match_score = 0.0f;
  sel_.coasting = false;
  apply(cmd, tracks);
  const cv::Mat* img = (frame != nullptr && !frame->empty()) ? frame : nullptr;

  // Locked: follow the same ID; hysteresis against rivals (closest policy).
  if (sel_.state == SelectState::kLocked) {
    const int i = find(tracks, sel_.selected_id);
    const int ic = i < 0 ? find_coasting(tracks, sel_.selected_id) : -1;
    if (ic >= 0) {
      // Brief detection gap: keep the lock and the ID, report the coasted prediction.
      sel_.target = tracks.tracks[static_cast<std::size_t>(ic)];
      sel_.has_target = true;
      sel_.coasting = true;
      return sel_;
    }
    if (i < 0) {
      sel_.state = SelectState::kLost;
      sel_.has_target = false;
      lost_since_ns_ = t_ns;
      sel_.candidate_id = 0;
      sel_.candidate_frames = 0;
    } else {
      sel_.target = tracks.tracks[static_cast<std::size_t>(i)];
      sel_.has_target = true;
      update_profile(tracks, i, img);
      if (sel_.policy == SelectPolicy::kClosestToCenter && p_.reselect_closer) {
        const float d_sel = (sel_.target.pos - p_.center).norm();
        int best = -1;
        float d_best = 0;
        for (std::size_t j = 0; j < tracks.tracks.size(); ++j) {
          const TrackReport& t = tracks.tracks[j];
          if (static_cast<int>(j) == i || !candidate(t)) continue;
          const float d = (t.pos - p_.center).norm();
          if (best < 0 || d < d_best) {
            best = static_cast<int>(j);
            d_best = d;
          }
        }
        if (best >= 0 && d_best + p_.switch_margin < d_sel) {
          const std::uint32_t id = tracks.tracks[static_cast<std::size_t>(best)].id;
          rival_frames_ = (id == rival_id_) ? rival_frames_ + 1 : 1;
          rival_id_ = id;
          if (rival_frames_ >= p_.switch_frames) {
            ++sel_.switches;
            lock(tracks.tracks[static_cast<std::size_t>(best)], true, t_ns);
            update_profile(tracks, best, img);
          }
        } else {
          rival_id_ = 0;
          rival_frames_ = 0;
        }
      }
      return sel_;
    }
  }

  // Lost: the same ID back, or re-identification by appearance only.
  if (sel_.state == SelectState::kLost) {
    sel_.lost_s = 1e-9f * static_cast<float>(t_ns - lost_since_ns_);
    const int same = find(tracks, sel_.selected_id);
    if (same >= 0) {
      ++sel_.reacquisitions;
      lock(tracks.tracks[static_cast<std::size_t>(same)], false, t_ns);
      update_profile(tracks, same, img);
      return sel_;
    }
    const bool can_reid = p_.reid_enabled && sel_.profile_valid;
    if (can_reid && sel_.lost_s <= p_.reid_timeout_s) {
      if (img == nullptr) {
        sel_.status = SelectStatus::kNoFrame;
        return sel_;
      }
      int best = -1;
      float s_best = -1.0f, s_second = 0.0f;
      for (std::size_t j = 0; j < tracks.tracks.size(); ++j) {
        const TrackReport& t = tracks.tracks[j];
        if (!candidate(t)) continue;
        if (app_.extract(*img, t.box, scratch_) != AppearanceStatus::kOk) continue;
        const float s = hist_similarity(scratch_, profile_);
        if (s > s_best) {
          s_second = std::fmax(s_second, s_best);
          s_best = s;
          best = static_cast<int>(j);
        } else {
          s_second = std::fmax(s_second, s);
        }
      }
      if (best >= 0) {
        sel_.match_score = s_best;
        sel_.score_valid = true;
      }
      if (best >= 0 && s_best >= p_.reid_min_score && s_best - s_second >= p_.reid_margin) {
        const std::uint32_t id = tracks.tracks[static_cast<std::size_t>(best)].id;
        sel_.candidate_frames = (id == sel_.candidate_id) ? sel_.candidate_frames + 1 : 1;
        sel_.candidate_id = id;
        if (sel_.candidate_frames >= p_.reid_confirm_frames) {
          ++sel_.reacquisitions;
          lock(tracks.tracks[static_cast<std::size_t>(best)], false, t_ns);
          update_profile(tracks, best, img);
          sel_.match_score = s_best;
          sel_.score_valid = true;
        }
      } else {
        sel_.candidate_id = 0;
        sel_.candidate_frames = 0;
      }
      return sel_;
    }
    // No re-identification possible (disabled, no profile, or timed out): search anew.
    sel_.state = SelectState::kSearching;
    sel_.selected_id = 0;
    sel_.candidate_id = 0;
    sel_.candidate_frames = 0;
    reset_profile();
  }

  // Searching / confirming by the policy.
  sel_.has_target = false;
  int best = -1;
  if (sel_.policy == SelectPolicy::kUserId) {
    best = find(tracks, user_id_);
    if (best >= 0) {  // the operator's choice needs no confirmation
      lock(tracks.tracks[static_cast<std::size_t>(best)], true, t_ns);
      update_profile(tracks, best, img);
      return sel_;
    }
    sel_.state = SelectState::kSearching;
    return sel_;
  }
  float d_best = 0;
  for (std::size_t j = 0; j < tracks.tracks.size(); ++j) {
    const TrackReport& t = tracks.tracks[j];
    if (!candidate(t)) continue;
    const float d = (t.pos - p_.center).norm();
    if (best < 0 || d < d_best) {
      best = static_cast<int>(j);
      d_best = d;
    }
  }
  if (best < 0) {
    sel_.state = SelectState::kSearching;
    sel_.candidate_id = 0;
    sel_.candidate_frames = 0;
    return sel_;
  }
  const std::uint32_t id = tracks.tracks[static_cast<std::size_t>(best)].id;
  sel_.candidate_frames = (id == sel_.candidate_id) ? sel_.candidate_frames + 1 : 1;
  sel_.candidate_id = id;
  sel_.state = SelectState::kConfirming;
  if (sel_.candidate_frames >= p_.confirm_frames) {
    lock(tracks.tracks[static_cast<std::size_t>(best)], true, t_ns);
    update_profile(tracks, best, img);
  }
  return sel_;
}

}  // namespace kestrel::algo
