// Track selection (paper "Track Selection"): chooses the one good track the controller
// follows, with configurable policies:
//   kClosestToCenter  the good track minimizing ||eps_i - center|| (paper: min ||eps_i||);
//   kUserId           the track ID given by a ground command (SelectCommand::kSelectId);
// and, on top of either, re-identification: while a track is locked an appearance profile
// of it (appearance.h: kernel-weighted HSV or grey histogram of its box in the current frame)
// is built online; when the locked track disappears (lost, occluded, or dropped by the
// tracker, which never reuses IDs) the selector is kLost and re-acquires ONLY a track whose
// appearance matches the profile (score >= reid_min_score, ahead of the runner-up by
// reid_margin, for reid_confirm_frames consecutive steps), not the nearest or newest one.
// Hysteresis: a new lock needs confirm_frames consecutive steps as the best candidate; a
// locked track is kept until lost, or (closest policy with reselect_closer) until another is
// closer by switch_margin for switch_frames consecutive steps. The profile is updated (blended) only
// while the locked box matches it and overlaps no other track's box (so occluders and
// crossing targets do not leak in). The state is reported in Selection. Capacity: kMaxTracks
// candidates; the frame is optional (no frame: no re-identification). No allocation after
// init() (asserted by tests/select); time comes in as an argument.
#pragma once
#include <cstdint>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "algo/select/appearance.h"
#include "algo/types/types.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo {

enum class SelectPolicy : std::uint8_t { kClosestToCenter = 0, kUserId };

enum class SelectState : std::uint8_t {
  kSearching = 0,  // no target; looking for one by the policy
  kConfirming,     // a candidate is being confirmed (hysteresis), not yet reported
  kLocked,         // following selected_id
  kLost,           // selected track gone; re-identifying by appearance
};

enum class SelectStatus : std::uint8_t {
  kOk = 0,
  kNotInitialized,
  kInvalidArgument,  // bad parameters (init) or a malformed track list
  kNoFrame,          // re-identification needed a frame and none (or a bad one) was given
};

// kSelectBox / kSelectPoint designate a target in the image (a ground station's
// MAV_CMD_CAMERA_TRACK_RECTANGLE / TRACK_POINT, kestrel-replay --select-box / --select-point):
// `box` in normalized image coordinates of the frame the command comes with (a point: a box of
// zero size; algo/select/designation.h builds them from pixels or 0..1 image fractions). The
// vision pipeline turns them into a designated track (algo/target) and a kSelectId; the
// selector itself treats them as kSelectId of `id` (0: none yet).
struct SelectCommand {
  enum class Kind : std::uint8_t { kNone = 0, kSelectId, kClear, kSetPolicy, kSelectBox, kSelectPoint };
  Kind kind = Kind::kNone;
  std::uint32_t id = 0;                                 // kSelectId
  SelectPolicy policy = SelectPolicy::kClosestToCenter;  // kSetPolicy
  Box box{};                                            // kSelectBox / kSelectPoint
};

struct SelectParams {
  SelectPolicy policy = SelectPolicy::kClosestToCenter;
  Eigen::Vector2f center{0.0f, 0.0f};  // image point the closest-to-centre policy measures from
  int confirm_frames = 3;        // steps a new candidate must be the best before it is locked
  // Closest policy after a lock: false (default) keeps the locked track until it is lost (the
  // min ||eps|| rule picks the target at acquisition; a passer-by crossing the image centre
  // does not hijack the follow, and the controller keeps the target near eps_d anyway);
  // true re-applies the rule with hysteresis: a rival closer by switch_margin for
  // switch_frames consecutive steps takes over.
  bool reselect_closer = false;
  float switch_margin = 0.1f;    // normalized image units
  int switch_frames = 15;
  // Coasting: the tracker keeps reporting a track that misses measurements (not good after
  // tracker.good_max_coast_s, removed after track_timeout_s). While the locked ID is still
  // reported (finite) and its last measurement is at most coast_max_s old, the selection stays
  // kLocked on it with `coasting` set and the coasted prediction as target, so a brief
  // detection gap keeps the same ID (the controller decides how long it follows a coasting
  // target: FollowParams::coast_s). 0: a track that is not good is lost at once (old
  // behaviour). The appearance profile is not updated from a coasting box.
  float coast_max_s = 1.0f;
  bool reid_enabled = true;
  float reid_min_score = 0.7f;   // Bhattacharyya coefficient needed to re-acquire
  float reid_margin = 0.1f;      // best score must beat the runner-up by this
  int reid_confirm_frames = 3;   // consecutive steps the same candidate must win
  float reid_timeout_s = 10.0f;  // lost longer: forget the profile, back to kSearching
  float profile_alpha = 0.05f;   // profile blending weight per step once initialised
  int profile_init_frames = 5;   // steps averaged before the profile is usable
  float profile_min_score = 0.6f;// blend only while the locked box matches at least this
  AppearanceParams appearance;
};

// The YAML keys of section `selection` (rtos_shim/containers/param_table.h).
inline constexpr const char* kSelectPolicyNames[] = {"center", "user", nullptr};

inline constexpr rt::ParamDef kSelectParamTable[] = {
    rt::choice<SelectParams>("policy", [](SelectParams& p) -> auto& { return p.policy; }, kSelectPolicyNames,
        "center (the track closest to the image centre) | user (the ID a ground command names, MAV_CMD_USER_3)"),
    rt::param<SelectParams>("reid", [](SelectParams& p) -> auto& { return p.reid_enabled; },
        "re-acquire a lost target by its colour profile"),
    rt::param<SelectParams>("confirm_frames", [](SelectParams& p) -> auto& { return p.confirm_frames; }, 1, 100, "",
        "steps a new candidate must be the best before it is locked"),
    rt::param<SelectParams>("reid_min_score", [](SelectParams& p) -> auto& { return p.reid_min_score; }, 0, 1, "",
        "Bhattacharyya coefficient needed to re-acquire"),
    rt::param<SelectParams>("reid_timeout_s", [](SelectParams& p) -> auto& { return p.reid_timeout_s; }, 0.1, 3600, "s",
        "lost longer: forget the profile"),
    rt::param<SelectParams>("coast_max_s", [](SelectParams& p) -> auto& { return p.coast_max_s; }, 0, 10, "s",
        "keep the lock on a coasting track (same ID) while its last measurement is this recent"),
};

struct Selection {
  SelectPolicy policy = SelectPolicy::kClosestToCenter;
  SelectState state = SelectState::kSearching;
  SelectStatus status = SelectStatus::kNotInitialized;
  bool has_target = false;
  bool coasting = false;          // target is the locked track's coasted prediction (not good)
  std::uint32_t selected_id = 0;  // locked (or last locked while kLost) track ID, 0: none
  TrackReport target;             // copy of the selected track (valid if has_target)
  float match_score = 0.0f;       // appearance score: locked box vs profile, or best candidate while lost
  bool score_valid = false;
  bool profile_valid = false;
  std::uint32_t candidate_id = 0;  // being confirmed (kConfirming / kLost)
  int candidate_frames = 0;
  std::uint32_t switches = 0;        // lock changes by the policy (not re-acquisitions)
  std::uint32_t reacquisitions = 0;  // lost -> locked by appearance or by the same ID
  float lost_s = 0.0f;               // time in kLost
  std::int64_t t_ns = 0;
  const TrackReport* target_ptr() const { return has_target ? &target : nullptr; }
};

class TrackSelector {
 public:
  SelectStatus init(const SelectParams& p);
  // One step per track list. frame: the image the track list refers to (may be nullptr).
  const Selection& step(const TrackList& tracks, const cv::Mat* frame, const SelectCommand& cmd,
                        std::int64_t t_ns);
  const Selection& selection() const { return sel_; }
  const Histogram& profile() const { return profile_; }

 private:
  void apply(const SelectCommand& cmd, const TrackList& tracks);
  void lock(const TrackReport& tr, bool new_target, std::int64_t t_ns);
  void reset_profile();
  int find(const TrackList& tracks, std::uint32_t id) const;
  int find_coasting(const TrackList& tracks, std::uint32_t id) const;  // locked ID reported, not good
  bool candidate(const TrackReport& tr) const;
  void update_profile(const TrackList& tracks, int idx, const cv::Mat* frame);

  SelectParams p_;
  bool init_ = false;
  AppearanceExtractor app_;
  Histogram profile_;
  int profile_n_ = 0;
  Histogram scratch_;
  Selection sel_;
  std::uint32_t user_id_ = 0;
  std::uint32_t rival_id_ = 0;
  int rival_frames_ = 0;
  std::int64_t lost_since_ns_ = 0;
};

}  // namespace kestrel::algo
