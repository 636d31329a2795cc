// Multi-view evidence for the plane + parallax classifier (issue 9). A static point's
// parallax gamma stays inside its static interval in every frame; a slow mover along the
// epipolar lines (e.g. a target followed at a slightly different speed) leaves a small excess
// of the same sign frame after frame. This object keeps, per feature ID of the tracker, an
// exponentially-weighted sum S_k = decay S_{k-1} + x_k of the signed excess x_k (in sigmas,
// ParallaxMeasurement::excess_sigmas) and its variance W_k = decay^2 W_{k-1} + 1, and upgrades
// a label to kMoving when |S_k| / sqrt(W_k) > moving_sigmas after min_frames observations.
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
  double moving_sigmas = 3.5;  // threshold on |S| / sqrt(W)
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
  // One frame: ids[i], parallax[i] and labels[i] describe correspondence i (same order as
  // classify_motion's spans). Updates labels in place. kSizeMismatch if sizes differ.
  MotionSegStatus update(std::span<const std::uint32_t> ids, std::span<const ParallaxMeasurement> parallax,
                         std::span<MotionLabel> labels, MultiViewStats* stats = nullptr);
  // Accumulated |S| / sqrt(W) of an ID (0 if unknown), for diagnostics.
  double score(std::uint32_t id) const;

 private:
  struct Entry {
    std::uint32_t id = 0;
    std::uint32_t last_frame = 0;
    float sum = 0, weight = 0;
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
