// R-RANSAC tracker configuration: compile-time capacities, run-time parameters with their
// documented defaults, the module's status codes and its event counters.
//
// Units: positions in normalized image coordinates (x/z, y/z) of the current frame, velocities
// per second, times in seconds (parameters) or int64 nanoseconds (interfaces). Gates are
// chi-square thresholds on squared Mahalanobis distances. The YAML `tracker:` section
// (app/core/app_config.cpp, app/kestrel/kestrel.example.yaml) sets the run-time fields. The
// defaults below suit a 30 Hz camera with a ~90 deg horizontal field of view and measurement
// noise of a few 1e-3 (tests/mtt scenarios A-F), and also 10 fps real footage (tests/replay).
// Counts in scans (min_init_score, early_stop_score, window_scans) last 3x longer at 10 fps:
// min_init_score 7 means a first ID after 0.7 s at 10 fps, 0.23 s at 30 Hz.
#pragma once
#include <cstddef>
#include <cstdint>

#include "algo/types/types.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo::mtt {

// --- compile-time capacities ----------------------------------------------------------
constexpr std::size_t kMaxWindowScans = 32;                    // sliding window length N (<= 64: hit bitmask)
constexpr std::size_t kMaxScanMeasurements = kMaxMeasurements;  // per scan (types.h, 64)
constexpr std::size_t kMaxBank = kMaxTracks;                    // bank size M (types.h, 16)
constexpr std::size_t kMaxInitPerScan = 4;                      // RANSAC initializations per scan
static_assert(kMaxWindowScans <= 64, "track hit history is a 64-bit mask");

enum class Status : std::uint8_t {
  kOk = 0,
  kTimeNotIncreasing,     // scan.t_ns <= previous scan time: scan ignored, state unchanged
  kRejectedMeasurements,  // some measurements were NaN/inf/non-positive-definite and were dropped
  kNoMotion,              // FrameMotion invalid or unusable: tracks coasted with inflated covariance
  kBankFull,              // a new track did not fit the bank (or a weaker one was pruned for it)
  kInvalidParams,         // (config_status only) parameters were out of range and were clamped
};
// step() reports the first condition in the order above; TrackerStats counts all of them.

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kTimeNotIncreasing: return "time not increasing";
    case Status::kRejectedMeasurements: return "rejected measurements";
    case Status::kNoMotion: return "no motion (coasting)";
    case Status::kBankFull: return "bank full";
    case Status::kInvalidParams: return "invalid params";
  }
  return "?";
}

struct TrackerParams {
  // --- measurement window ---
  std::size_t window_scans = 15;     // N: scans kept for initialization (<= kMaxWindowScans)

  // --- track bank and model (constant velocity) ---
  std::size_t max_tracks = 10;       // M: bank size (<= kMaxBank)
  double process_noise = 0.005;      // q: spectral density of the white-noise acceleration,
                                     //   (1/s^2)^2*s, normalized units
  double maneuver_max_q_scale = 100; // adaptive process noise: a track's q is scaled by
                                     //   clamp((NIS / 2)^2, 1, this), NIS its last update's
                                     //   normalized innovation squared (expected 2): low q keeps
                                     //   crossing targets apart, a turn raises it (1: off)
  double meas_var_floor = 1e-6;      // added to every measurement covariance diagonal

  // --- RANSAC initialization ---
  std::size_t ransac_iterations = 40;     // hypotheses per initialization attempt
  std::size_t min_init_score = 7;         // min. distinct window scans with an inlier for a new track
  std::size_t early_stop_score = 12;      // stop RANSAC as soon as a hypothesis reaches this score
  std::size_t max_init_per_scan = 2;      // new tracks per scan (<= kMaxInitPerScan)
  double init_gate = 11.8;                // chi2(2) gate for hypothesis inliers (99.7 %)
  double init_cov_scale = 2.0;            // inlier test uses init_cov_scale * R (hypothesis error)
  double init_max_chi2_per_dof = 2.5;     // WLS residual chi2 / dof of the final inliers (consensus check)
  double max_speed = 0.5;                 // fastest plausible target, normalized units per second
  std::uint64_t seed = 0x6b657374726c31ull;  // PRNG seed (PCG32); same seed + inputs -> same tracks
  double init_vel_var = 0.04;             // velocity variance at the first inlier of a new track

  // --- association and update ---
  double gate = 11.8;                     // chi2(2) association gate on nu' S^-1 nu (99.7 %)
  // Partial measurements: each track keeps a slowly shrinking estimate of its target's extent
  // (box width and height: a larger box is taken at once, a smaller one with weight
  // extent_shrink_alpha per update). A measurement whose box is narrower by d on an axis saw
  // part of the target only (half under a tree, or half labelled static), and its centre is
  // uncertain by about d/2 there: partial_var_scale * d^2 is added to that axis' variance for
  // the gate and the update. 0: off.
  double partial_var_scale = 10.0;
  double extent_shrink_alpha = 0.02;
  // A new track's velocity: R-RANSAC fits it to the window's positions, and the box midpoint of
  // a car that starts moving (half of it labelled moving yet) jumps from scan to scan, so the
  // fitted velocity can be several times the car's. A feature cluster carries its own velocity,
  // the mean compensated flow: the new track's velocity is updated with its current
  // measurement's, with this variance per axis, (1/s)^2. 0: off (positions only, as the paper).
  // Only at birth: on every scan the flow's parallax bias (a tall target, a moving camera)
  // pulls the track off its positions.
  double birth_meas_vel_var = 4e-4;

  // The designated track (Tracker::designate) takes a motion measurement only beside an
  // appearance measurement whose box holds its centre, and only if its box area is at most this
  // times the model's box: a group's box around the target is not the target.
  double designated_max_area = 1.5;
  double designated_consume_scale = 1.25;  // motion measurements centred in the model box grown by this are its

  // --- track management ---
  double track_timeout_s = 1.0;           // remove a track with no measurement for this long (T)
  double merge_gate = 9.49;               // chi2(4) on [p v] difference with P_i + P_j: merge below
  double merge_starved_s = 0.1;           // merge only if one of the pair got no measurement for
                                          //   this long (a duplicate starves; two crossing targets
                                          //   both keep theirs). 0: distance alone decides
  double good_inlier_ratio = 0.75;        // window scans with an inlier / window scans alive
  double keep_inlier_ratio = 0.35;        // an ID'd track stays reported good above this ratio
  double good_max_coast_s = 0.15;         // a track without a measurement for longer is not reported
                                          //   good (keeps its ID; removed after track_timeout_s)
  double good_min_age_s = 0.2;            // lifetime (from its first inlier) before a track is good
  double stationary_pos_var = 1e-4;       // position variance cap of a track held stationary
  double rating_lifetime_weight = 5.0;    // rating = window inliers + weight * min(age_s, 1 s)
  Eigen::Vector2f fov_min{-1.0f, -0.75f}; // field of view in normalized coordinates
  Eigen::Vector2f fov_max{1.0f, 0.75f};
  float fov_margin = 0.0f;                // a track is removed when its position leaves FOV+margin
  double no_motion_pos_var = 1e-4;        // added to position variances on a frame without H
  double no_motion_vel_var = 1e-3;        // added to velocity variances on a frame without H
};

// Event counters since construction (never reset by step()).
// The YAML keys of section `tracker` (rtos_shim/containers/param_table.h).

inline constexpr rt::ParamDef kTrackerParamTable[] = {
    rt::param<TrackerParams>("window_scans", [](TrackerParams& p) -> auto& { return p.window_scans; }, 2, kMaxWindowScans, "",
        "N: scans kept for RANSAC initialisation"),
    rt::param<TrackerParams>("max_tracks", [](TrackerParams& p) -> auto& { return p.max_tracks; }, 1, kMaxBank, "",
        "M: track bank size"),
    rt::param<TrackerParams>("process_noise", [](TrackerParams& p) -> auto& { return p.process_noise; }, 1e-6, 100, "1/s^3",
        "q: spectral density of the white-noise acceleration, normalized image units"),
    rt::param<TrackerParams>("maneuver_max_q_scale", [](TrackerParams& p) -> auto& { return p.maneuver_max_q_scale; }, 1, 1e6, "",
        "adaptive process noise (turning targets): a track's q is scaled by clamp((NIS / 2)^2, 1, this), NIS its last update's"),
    rt::param<TrackerParams>("ransac_iterations", [](TrackerParams& p) -> auto& { return p.ransac_iterations; }, 1, 1000, "",
        "hypotheses per initialisation attempt"),
    rt::param<TrackerParams>("min_init_score", [](TrackerParams& p) -> auto& { return p.min_init_score; }, 2, kMaxWindowScans, "",
        "window scans with an inlier a new track needs"),
    rt::param<TrackerParams>("early_stop_score", [](TrackerParams& p) -> auto& { return p.early_stop_score; }, 2, kMaxWindowScans, "",
        "RANSAC stops at a hypothesis with this score"),
    rt::param<TrackerParams>("init_cov_scale", [](TrackerParams& p) -> auto& { return p.init_cov_scale; }, 0.1, 100, "",
        "a hypothesis' inliers are gated on this times the measurement covariance"),
    rt::param<TrackerParams>("init_max_chi2_per_dof", [](TrackerParams& p) -> auto& { return p.init_max_chi2_per_dof; }, 0.1, 1000, "",
        "the final inliers must fit one trajectory with at most this chi2 per degree of freedom"),
    rt::param<TrackerParams>("max_speed", [](TrackerParams& p) -> auto& { return p.max_speed; }, 1e-3, 100, "1/s",
        "fastest plausible target, normalized image units per second"),
    rt::param<TrackerParams>("gate", [](TrackerParams& p) -> auto& { return p.gate; }, 0.5, 1000, "",
        "chi2(2) association gate"),
    rt::param<TrackerParams>("partial_var_scale", [](TrackerParams& p) -> auto& { return p.partial_var_scale; }, 0, 1000, "",
        "a measurement narrower than its track's extent is partial: this times the missing width^2 (height^2) is added to its variance; 0: off"),
    rt::param<TrackerParams>("extent_shrink_alpha", [](TrackerParams& p) -> auto& { return p.extent_shrink_alpha; }, 1e-4, 1, "",
        "the track extent shrinks towards a smaller box by this per update"),
    rt::param<TrackerParams>("birth_meas_vel_var", [](TrackerParams& p) -> auto& { return p.birth_meas_vel_var; }, 0, 1, "1/s^2",
        "a new track's velocity is updated with its measurement's own (the features' mean flow) at this variance; 0: off"),
    rt::param<TrackerParams>("track_timeout_s", [](TrackerParams& p) -> auto& { return p.track_timeout_s; }, 0.05, 60, "s",
        "a track without a measurement this long is removed"),
    rt::param<TrackerParams>("good_inlier_ratio", [](TrackerParams& p) -> auto& { return p.good_inlier_ratio; }, 0, 1, "",
        "window scans with an inlier per scan alive for a good track"),
    rt::param<TrackerParams>("keep_inlier_ratio", [](TrackerParams& p) -> auto& { return p.keep_inlier_ratio; }, 0, 1, "",
        "an ID'd track stays good above this ratio"),
    rt::param<TrackerParams>("good_min_age_s", [](TrackerParams& p) -> auto& { return p.good_min_age_s; }, 0, 60, "s",
        "a track is good only after this lifetime"),
    rt::param<TrackerParams>("good_max_coast_s", [](TrackerParams& p) -> auto& { return p.good_max_coast_s; }, 0, 60, "s",
        "a track without a measurement for longer is not good"),
};


struct TrackerStats {
  std::uint64_t scans = 0;                 // accepted scans
  std::uint64_t time_not_increasing = 0;   // rejected scans
  std::uint64_t rejected_measurements = 0; // NaN/inf/non-PD measurements dropped
  std::uint64_t no_motion_frames = 0;      // frames coasted without a usable homography
  std::uint64_t dropped_by_transform = 0;  // stored measurements/tracks lost by the transform (behind camera)
  std::uint64_t tracks_born = 0;
  std::uint64_t tracks_pruned = 0;         // removed for a better one (bank full)
  std::uint64_t births_refused = 0;        // new tracks refused (bank full of better tracks)
  std::uint64_t tracks_merged = 0;
  std::uint64_t tracks_timed_out = 0;
  std::uint64_t tracks_left_fov = 0;
  std::uint64_t ids_issued = 0;
  std::uint64_t ransac_hypotheses = 0;
};

}  // namespace kestrel::algo::mtt
