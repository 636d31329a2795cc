// The designated target: the one the user chose (SelectCommand kSelectBox / kSelectPoint /
// kSelectId), kept by its appearance model (target_model.h) together with the R-RANSAC tracker.
// Per frame, around mtt::Tracker::step:
//  1. measure(): the designated track of the previous frame is moved into this frame by the
//     frame homography H and its own velocity; the model is searched in a window around that
//     prediction (radius: a fraction of the box, at least min_radius_px). A match of at least
//     min_score is the track's appearance measurement for this step (its own covariance,
//     sigma_px, larger for a weaker match); the template learns from it.
//  2. Tracker::step(scan, H, tracks, measurement): motion measurements keep every other target
//     and birth tracks; the designated track is updated by the model alone while it matches.
//  3. after_step(): designations from the command; a lost target (no match) is searched for
//     around where it was predicted, the window growing per frame, and every wide_period frames
//     in a wide window at more scales against the template and the stored first one. It is
//     re-acquired by a match of at least reacquire_score for reacquire_frames consecutive
//     frames, or at once when a motion track whose box the model matches that well shows up
//     (motion and appearance agree): that track takes the designation; else a new designated
//     track starts at the match. A stop gives no motion measurement but the model still
//     matches, so following goes on. After lost_timeout_s without a match the designation ends.
// Fixed capacity: everything lives in the object; no allocation after init().
#pragma once
#include <cstdint>

#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "algo/mtt/tracker.h"
#include "algo/select/track_selector.h"
#include "algo/target/target_model.h"
#include "algo/types/types.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo::target {

struct TargetParams {
  bool enabled = true;
  TargetModelParams model{};
  float min_score = 0.45f;        // NCC that keeps the target (measurement for its track)
  float reacquire_score = 0.7f;   // NCC that re-finds a lost target
  int reacquire_frames = 2;       // consecutive frames the re-found match must hold (own search)
  int short_gap_frames = 5;       // lost this few frames: min_score still keeps it in the predicted window
  float stored_min_score = 0.3f;  // the template learns, and a lost target is re-found, only where
                                  //   the stored first template matches at least this
  float radius_box = 0.5f;        // search radius while following, times the box's longer side ...
  float min_radius_px = 8.0f;     // ... at least this (pixels)
  float lost_growth = 0.25f;      // lost: the radius grows by this fraction per lost frame ...
  float max_radius_box = 3.0f;    // ... up to this times the box's longer side
  int wide_period = 4;            // lost: every this many frames, a wide search (more scales)
  float sigma_px = 1.5f;          // measurement standard deviation of a perfect match (pixels)
  float lost_timeout_s = 20.0f;   // lost longer: the designation ends
  float point_radius = 0.15f;     // kSelectPoint: nearest good track within this (normalized)
  int max_candidates = 2;         // lost: motion tracks (nearest first) matched per frame
  // A target's size changes slowly: a reference size starts at the designated box and moves
  // toward the matched size by size_alpha per match; the model's scale search may differ from
  // it by max_size_ratio at most (either way; twice that while lost), so it cannot run away.
  float max_size_ratio = 1.4f;
  float size_alpha = 0.1f;
};

// The YAML keys of section `target` (rtos_shim/containers/param_table.h).
inline constexpr rt::ParamDef kTargetParamTable[] = {
    rt::param<TargetParams>("enabled", [](TargetParams& p) -> auto& { return p.enabled; },
        "the designated target (a ground-station box or point) gets an appearance model: a template (colour from a BGR frame, else grey) matched by normalized cross-correlation where its track predicts it"),
    rt::param<TargetParams>("min_score", [](TargetParams& p) -> auto& { return p.min_score; }, -0.99, 0.99, "",
        "NCC that keeps the target"),
    rt::param<TargetParams>("reacquire_score", [](TargetParams& p) -> auto& { return p.reacquire_score; }, -0.99, 0.99, "",
        "NCC that re-finds it once lost"),
    rt::param<TargetParams>("template_px", [](TargetParams& p) -> auto& { return p.model.template_px; }, 4, static_cast<double>(kTemplateMaxPx), "px",
        "template longer side at the model scale (cost grows with its square)"),
    rt::param<TargetParams>("learn_rate", [](TargetParams& p) -> auto& { return p.model.learn_rate; }, 0, 1, "",
        "template blending weight per frame while it matches"),
    rt::param<TargetParams>("sigma_px", [](TargetParams& p) -> auto& { return p.sigma_px; }, 0.01, 100, "px",
        "measurement standard deviation of a perfect match"),
    rt::param<TargetParams>("lost_timeout_s", [](TargetParams& p) -> auto& { return p.lost_timeout_s; }, 0, 3600, "s",
        "lost this long: the designation ends"),
};

enum class TargetState : std::uint8_t { kIdle = 0, kTracking, kLost };

struct TargetStatus {
  TargetState state = TargetState::kIdle;
  std::uint32_t id = 0;   // the designated track (0: none now)
  float score = 0.0f;     // best NCC this frame
  bool measured = false;  // the model gave its track a measurement this frame
  int lost_frames = 0;
  std::uint32_t reacquisitions = 0;
};

class DesignatedTarget {
 public:
  bool init(const TargetParams& p, const CameraModel& cam);
  bool enabled() const { return p_.enabled; }
  // Step 1 (see above). img: the frame, BGR (matched in colour) or grey, the same type on every
  // frame of a designation. prev: the previous frame's track list. nullptr: no measurement.
  const Measurement* measure(const cv::Mat& img, const FrameMotion& motion, const TrackList& prev, std::int64_t t_ns);
  // Step 3. cmd: this frame's selection command; returns the one the selector gets (a
  // designation becomes kSelectId of the designated track; a re-acquisition too).
  SelectCommand after_step(const cv::Mat& img, mtt::Tracker& tracker, TrackList& tracks, const SelectCommand& cmd,
                           std::int64_t t_ns);
  const TargetStatus& status() const { return st_; }
  void reset();

 private:
  PxRect to_px(const Box& b) const;
  Box to_box(const PxRect& r) const;
  Measurement measurement(const PxRect& r, float score) const;
  bool start(const cv::Mat& img, const PxRect& r, std::int64_t t_ns);
  float radius(const PxRect& r) const;

  TargetParams p_;
  CameraModel cam_;
  TargetModel model_;
  bool init_ = false;
  TargetStatus st_;
  PxRect last_{};           // the target's last box (pixels, the frame it was seen in, moved by H since)
  float ref_w_ = 0, ref_h_ = 0;  // the designated box's size moved by H's scale since (pixels)
  Eigen::Vector2f vel_n_ = Eigen::Vector2f::Zero();  // its track's last velocity (normalized / s)
  Measurement meas_{};
  bool have_meas_ = false;  // this frame's measurement (meas_) is valid
  ModelMatch found_{};      // lost: this frame's re-found match
  int found_frames_ = 0;
  std::int64_t lost_since_ns_ = 0, last_t_ns_ = 0;
};

}  // namespace kestrel::algo::target
