// R-RANSAC track initialization (paper, "Track Initialization"; Niedfeldt & Beard 2014):
// from the free (unassociated) measurements of the window, repeatedly draw a minimal subset
// -- one measurement of the current scan plus one measurement of an earlier scan, drawn among
// those reachable at `max_speed` -- fit the trajectory p(tau) = p + v tau by weighted least
// squares (weights R^-1), count as score the number of distinct scans holding an inlier
// (squared Mahalanobis distance under init_gate with init_cov_scale * R), stop early at
// early_stop_score, and refit the best hypothesis by WLS on all its inliers (one local
// optimization step). The result is the hypothesis with its inliers (at most one per scan).
// Capacity: kMaxWindowScans inliers; no heap; the PRNG is passed in (seeded by the tracker).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "algo/mtt/frame_transform.h"
#include "algo/mtt/measurement_window.h"
#include "algo/mtt/prng.h"
#include "algo/mtt/tracker_params.h"

namespace kestrel::algo::mtt {

struct InlierRef {
  std::uint8_t age = 0;    // scan age in the window (0 = current)
  std::uint8_t index = 0;  // measurement index in that scan
};

struct Hypothesis {
  Vec6 theta = Vec6::Zero();  // [p v a] at the current scan time (tau = 0); a = 0
  std::size_t score = 0;      // distinct scans with an inlier
  std::size_t n_inliers = 0;
  std::array<InlierRef, kMaxWindowScans> inliers{};  // sorted by age, one per scan
};

// Weighted least-squares fit of p + v tau. tau_s: time of each point relative to the reference
// time; W: inverse covariances. False if under-determined or ill-conditioned.
bool fit_trajectory(const double* tau_s, const Vec2* z, const Mat2* W, std::size_t n, Vec6& theta);

class RansacInitializer {
 public:
  // Runs one RANSAC search; true if the best hypothesis reaches params.min_init_score.
  // hypotheses_tried is incremented by the number of hypotheses generated.
  bool find(const MeasurementWindow& window, const TrackerParams& params, Pcg32& rng, Hypothesis& best,
            std::uint64_t& hypotheses_tried);

 private:
  // Score of theta over the window (early exit once it cannot beat `to_beat`); fills `out` when
  // collect is true.
  std::size_t score(const MeasurementWindow& window, const Vec6& theta, float thr, std::size_t to_beat,
                    bool collect, Hypothesis* out) const;
  std::array<std::uint8_t, kMaxScanMeasurements> current_free_{};
  std::array<std::uint8_t, kMaxWindowScans> earlier_{};
  std::array<double, kMaxWindowScans> tau_{};
};

}  // namespace kestrel::algo::mtt
