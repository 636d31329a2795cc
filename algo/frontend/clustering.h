// Target measurements from moving features: fixed-capacity single-linkage clustering (union-find
// over pairs closer than a radius, normalized coordinates) of the features the motion
// classifier labelled moving, the paper's "apparent feature motion" measurement source
// (Section "Visual Front End": the centre of each group of moving features is a point
// measurement for R-RANSAC). Each cluster of at least min_size features becomes a Measurement:
// centroid, apparent velocity = mean of (eps_k - pi(H eps_{k-1})) / dt (flow compensated by the
// homography, so the camera's own motion is removed), position covariance = sample covariance /
// n + a floor, axis-aligned box of the members.
// Optionally (far_radius > radius) pairs up to far_radius apart link too when their flows agree.
// Capacity: kMaxFeatures input points (O(n^2) pair test on the MOVING subset only), at most
// kMaxMeasurements clusters kept (the largest ones when there are more).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "algo/features/feature_tracker.h"
#include "algo/types/types.h"

namespace kestrel::algo {

struct ClusterParams {
  float radius = 0.04f;        // link distance, normalized units (~20 px at f = 500)
  int min_size = 3;            // features per measurement
  float cov_floor = 4e-6f;     // added to the covariance diagonal, normalized^2 (~1 px at f = 500)
  float max_extent = 0.5f;     // clusters wider than this (normalized) are dropped (not a target)
  // Flow-aware linking: a pair farther than `radius` but closer than `far_radius` still links
  // when the two homography-compensated flows differ by less than `flow_tol` (normalized per
  // frame). The ends of one slow rigid target share its flow; a target crossing it does not.
  // far_radius <= radius: off.
  float far_radius = 0.0f;
  float flow_tol = 0.0f;
  // Position = centroid + box_weight * (box centre - centroid). 0: the paper's centroid. The
  // features of a box seen from behind and above crowd on its near face, so their centroid lies
  // nearer than the box's centre; the midpoint of the members' extent does not depend on where
  // the texture is dense.
  float box_weight = 0.0f;
};

struct ClusterInput {
  Eigen::Vector2f pos;   // eps_k (normalized)
  Eigen::Vector2f flow;  // eps_k - pi(H eps_{k-1}) (normalized, per frame)
};

class FeatureClusterer {
 public:
  // Groups pts[0..n) and appends measurements to scan (cleared first). dt_s > 0.
  // Returns the number of clusters found before the capacity cut.
  std::size_t run(const ClusterInput* pts, std::size_t n, float dt_s, const ClusterParams& p, MeasurementScan& scan);
  // Cluster index (0..) of input i after run(), or -1 if it belongs to no measurement.
  int label(std::size_t i) const { return i < n_ ? label_[i] : -1; }

 private:
  int find(int i);
  std::array<std::int16_t, kMaxFeatures> parent_{};
  std::array<std::int16_t, kMaxFeatures> label_{};
  std::array<std::int16_t, kMaxFeatures> root_count_{};
  std::array<std::int16_t, kMaxFeatures> root_slot_{};
  std::array<std::int16_t, kMaxFeatures> order_{};
  std::size_t n_ = 0;
};

}  // namespace kestrel::algo
