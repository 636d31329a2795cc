// Multi-view evidence for the plane + parallax classifier (issue 9). A static point's
// parallax gamma stays inside its static interval [g_lo, g_hi] in every frame; a slow mover
// along the epipolar lines (e.g. a target followed at a slightly different speed) falls
// outside it by a small amount of the same sign frame after frame. Per feature ID of the
// tracker this object keeps exponentially-weighted sums of the UNCLIPPED signed distances to
// both bounds, in sigmas (ParallaxMeasurement::lo_sigmas / hi_sigmas):
//   L_k = decay L_{k-1} + lo_k,  U_k = decay U_{k-1} + hi_k,  W_k = decay^2 W_{k-1} + 1,
// and upgrades a label to kMoving when L_k / sqrt(W_k) < -moving_sigmas or
// U_k / sqrt(W_k) > moving_sigmas after min_frames observations: a one-sided test of the mean
// distance against each bound, with frame-pair noise taken as independent (as KLT drift is).
// Unclipped sums matter: a static point AT a bound (ground, tallest structure) has mean 0 and
// its sum stays noise, whereas a sum of excesses clipped to the outside (the first version)
// drifts away from 0 for it and needed a higher threshold (recall 0.72 vs 0.9+ on the test).
// It never downgrades a single-frame kMoving. Note the limit: a target moving exactly along the
// camera translation at constant speed is indistinguishable from a static point in ANY number of
// views (it behaves like a static point at another depth), so accumulation helps with noise and
// slow movers, not with that ambiguity. Fixed capacity kMaxMultiViewFeatures (open-addressing
// table keyed by ID, entries not seen for max_age_frames are recycled); no heap.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include "algo/motion_seg/motion_seg.h"

namespace kestrel::algo {

constexpr std::size_t kMaxMultiViewFeatures = 2048;  // power of two

struct MultiViewParams {
  double decay = 0.95;         // per-frame forgetting of the excess sum
  double moving_sigmas = 3.0;  // threshold on -L / sqrt(W) and U / sqrt(W) (one-sided 0.13 % for a static point at a bound)
  int min_frames = 3;          // observations before accumulated evidence may flag a feature
  int max_age_frames = 30;     // an ID unseen this long is forgotten
};

struct MultiViewStats {
  std::size_t upgraded = 0;  // labels turned kMoving by accumulated evidence this frame
  std::size_t tracked = 0;   // IDs in the table
  std::size_t dropped = 0;   // IDs that found no slot (table full)
};

class MultiViewParallax {
 public:
  explicit MultiViewParallax(const MultiViewParams& p = {}) : p_(p) {}
  void reset();
  // New parameters and an empty table, in place (the object is ~40 KB: no temporaries).
  void configure(const MultiViewParams& p) {
    p_ = p;
    reset();
  }
  // One frame: ids[i], parallax[i] and labels[i] describe correspondence i (same order as
  // classify_motion's spans). Updates labels in place. kSizeMismatch if sizes differ.
  MotionSegStatus update(std::span<const std::uint32_t> ids, std::span<const ParallaxMeasurement> parallax,
                         std::span<MotionLabel> labels, MultiViewStats* stats = nullptr);
  // Accumulated evidence max(-L, U) / sqrt(W) of an ID (0 if unknown), for diagnostics.
  double score(std::uint32_t id) const;

 private:
  struct Entry {
    std::uint32_t id = 0;
    std::uint32_t last_frame = 0;
    float sum_lo = 0, sum_hi = 0, weight = 0;
    std::uint16_t frames = 0;
    bool used = false;
  };
  Entry* find_or_insert(std::uint32_t id);
  const Entry* find(std::uint32_t id) const;

  MultiViewParams p_;
  std::array<Entry, kMaxMultiViewFeatures> table_{};
  std::uint32_t frame_ = 0;
  std::size_t used_ = 0;
};

}  // namespace kestrel::algo
