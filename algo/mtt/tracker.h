// R-RANSAC multiple-target tracker (paper, "R-RANSAC Multiple Target Tracker"; Niedfeldt &
// Beard, "Multiple target tracking using recursive RANSAC", ACC 2014; Petersen et al.) in
// normalized image coordinates of the current camera frame. Per scan, step():
//  1. moves every window measurement and every track from frame k-1 to frame k by H_{k-1}^k
//     (Theorem 1, eqs. 10-12, frame_transform.h); without a usable H the tracks coast with
//     inflated covariance and the window measurements get the same inflation;
//  2. predicts each track to the scan time with the real dt (kalman.h, constant velocity);
//  3. associates the scan's measurements to tracks (gated global nearest neighbour via an
//     optimal assignment) and updates the Kalman filters;
//  4. stores the scan in the sliding window; unassociated measurements stay available for
//     initialization until they expire;
//  5. initializes new tracks by RANSAC over the free window measurements (ransac_init.h),
//     each filtered through its inliers;
//  6. manages the bank: at most M tracks rated by window inliers and lifetime (the lowest is
//     pruned), merges tracks whose [p v] difference is within merge_gate, removes tracks
//     without a measurement for track_timeout_s or outside the field of view, and gives good
//     tracks (inlier ratio and lifetime above thresholds) a unique ID that is never reused.
// Capacities (compile time): kMaxWindowScans scans of kMaxScanMeasurements, kMaxBank tracks.
// All storage is inside the object (about 90 kB: construct it once at init, statically or on
// the heap, not on a small task stack); step() never allocates.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "algo/mtt/assignment.h"
#include "algo/mtt/frame_transform.h"
#include "algo/mtt/measurement_window.h"
#include "algo/mtt/prng.h"
#include "algo/mtt/ransac_init.h"
#include "algo/mtt/tracker_params.h"
#include "algo/types/types.h"

namespace kestrel::algo::mtt {

// One track of the bank (internal state; TrackReport is what leaves the tracker).
struct Track {
  Vec6 x = Vec6::Zero();          // [p v a] in the current frame
  Mat6 P = Mat6::Identity();
  std::int64_t t_birth_ns = 0;    // time of its first inlier
  std::int64_t t_update_ns = 0;   // time of its last associated measurement
  std::uint64_t hits = 0;         // bit k: the scan of age k held an associated measurement
  std::uint32_t scans_alive = 0;  // window scans since birth (capped at 64)
  std::uint32_t id = 0;           // 0 until good
  double q_scale = 1.0;           // process-noise scale from the last NIS (maneuver adaptation)
  bool good = false;
  Box box;                        // last associated extent ...
  Vec2 box_ref = Vec2::Zero();    // ... and the track position it was taken at
  std::int64_t t_stationary_ns = 0;  // last hold_stationary() (0: never)
  Vec2 meas_vel = Vec2::Zero();   // the last associated measurement's own velocity (flow) ...
  bool meas_vel_ok = false;       // ... if it had a finite one
  Vec2 extent = Vec2::Zero();     // the target's extent (w, h) as its measurements show it ...
  bool extent_ok = false;         // ... once it had one (TrackerParams::partial_var_scale)
};

class Tracker {
 public:
  explicit Tracker(const TrackerParams& params);

  // Processes one scan. `out` receives every track of the bank (good or not; id 0 until good).
  // designated: the appearance model's measurement of the designated track (algo/target) for
  // this scan, or nullptr. Motion and appearance must agree: with it, that track takes a motion
  // measurement only if its centre is inside the model's box and its box is at most
  // designated_max_area times the model's (not the target's group), and then the model's
  // measurement (its own covariance, its box); the motion measurements centred inside the box
  // are the same target's (not free to start a duplicate track). Without it the designated
  // track takes no motion measurement (it coasts while the model searches for it).
  Status step(const MeasurementScan& scan, const FrameMotion& motion, TrackList& out,
              const Measurement* designated = nullptr);

  // Designation (the user's chosen target): a new track at m (the current frame, after this
  // frame's step, at t_ns; before any step t_ns becomes the first scan time), good and with a
  // new ID at once; it is never pruned for a new track and survives a merge. Returns its ID, 0
  // if m is not usable. `out` is re-reported.
  std::uint32_t designate(const Measurement& m, std::int64_t t_ns, TrackList& out);
  // An existing ID'd track becomes the designated one (false: no such track).
  bool set_designated(std::uint32_t id);
  void clear_designated() { designated_id_ = 0; }
  std::uint32_t designated_id() const { return designated_id_; }

  // kOk, or kInvalidParams if the constructor had to clamp a parameter (see params()).
  Status config_status() const { return config_status_; }
  const TrackerParams& params() const { return p_; }
  const TrackerStats& stats() const { return stats_; }
  std::size_t num_tracks() const { return bank_.size(); }
  const Track& track(std::size_t i) const { return bank_[i]; }
  const MeasurementWindow& window() const { return window_; }
  void reset();

  // The target of track `id` stands still at `pos` (normalized, current frame) at the time of the
  // last step (algo/stationary: a stopped target gives no moving-feature measurement). The track
  // is put there with zero velocity, its velocity uncertainty reset to a new track's (a restart
  // is picked up by the next measurements) and its position variance capped at
  // stationary_pos_var; it counts as updated for good/timeout, and is reported `stationary`.
  // `out` is re-reported. false (nothing changed) if no such track or pos is not finite.
  bool hold_stationary(std::uint32_t id, const Eigen::Vector2f& pos, TrackList& out);

  // Inlier ratio over the window and the rating used for pruning.
  double inlier_ratio(const Track& t) const;
  double rating(const Track& t, std::int64_t now_ns) const;

 private:
  struct ScanMeas {
    Vec2 z = Vec2::Zero();
    Mat2 R = Mat2::Identity();
    Box box;
    Vec2 vel = Vec2::Zero();  // the measurement's own velocity (compensated flow), if vel_ok
    bool vel_ok = false;
    bool used = false;
  };
  void transform_bank(const Eigen::Matrix3d& H);
  void coast_bank();
  void associate_gnn(std::int64_t t_ns);
  int find_id(std::uint32_t id) const;
  bool fits_designated(const Track& t, const ScanMeas& m) const;
  // A new track's velocity update with its measurement's own (TrackerParams::birth_meas_vel_var);
  // nothing when off or unmeasured.
  void birth_velocity(Track& t, const ScanMeas& m) const;
  void assign(Track& t, const ScanMeas& m, std::int64_t t_ns, double nis);
  // m.R plus the variance of a partial measurement against track t's extent.
  Mat2 meas_cov(const Track& t, const ScanMeas& m) const;
  bool initialize(std::int64_t t_ns, bool& bank_full);
  void manage(std::int64_t t_ns);
  void report(std::int64_t t_ns, TrackList& out) const;

  TrackerParams p_;
  Status config_status_ = Status::kOk;
  TrackerStats stats_;
  MeasurementWindow window_;
  RansacInitializer ransac_;
  Pcg32 rng_;
  rt::StaticVector<Track, kMaxBank> bank_;
  rt::StaticVector<ScanMeas, kMaxScanMeasurements> meas_;
  GatedAssignment<kMaxBank, kMaxScanMeasurements> gnn_;
  std::uint32_t next_id_ = 1;
  std::uint32_t designated_id_ = 0;
  const Box* designated_box_ = nullptr;  // this step's appearance measurement box (nullptr: none)
  std::int64_t last_t_ns_ = 0;
  bool have_last_ = false;
};

}  // namespace kestrel::algo::mtt
