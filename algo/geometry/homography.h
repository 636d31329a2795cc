// Ground-plane homography between consecutive frames, eps_k ~ H eps_{k-1} (the paper's
// Eq. 3 and the inlier/outlier split M_k^in / M_k^out with threshold eta1). Minimal solver:
// Hartley-normalized 4-point DLT (exact 8x9 null vector); RANSAC with adaptive iteration count,
// degenerate-sample rejection (coincident points, any collinear triple of the 4), cheap
// sample pre-check (orientation consistency) and local optimization on the best consensus set
// (normalized least-squares DLT over all inliers, then Gauss-Newton on the one-sided transfer
// error |cur - pi(H prev)|, re-scoring after each refit). Double precision throughout.
// Allocation-free: inputs are spans, the inlier mask is a fixed array of kMaxCorrespondences.
// Capacity: kMaxCorrespondences correspondences per call.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "algo/geometry/ransac.h"

namespace kestrel::algo {

struct HomographyResult {
  GeometryStatus status = GeometryStatus::kNoConsensus;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // cur ~ H prev, H(2,2) = 1 (kOk only)
  std::array<std::uint8_t, kMaxCorrespondences> inlier{};  // 1: transfer error <= threshold
  std::size_t num_points = 0;
  std::size_t num_inliers = 0;
  int iterations = 0;            // hypotheses drawn
  double inlier_rms = 0.0;       // RMS transfer error of the inliers, normalized units
};

// Estimates H from correspondences prev[i] <-> cur[i] (normalized coordinates). On any status
// other than kOk, out.H is the identity and every inlier flag is 0 (never NaN).
GeometryStatus estimate_homography(std::span<const Eigen::Vector2d> prev,
                                   std::span<const Eigen::Vector2d> cur, const RansacParams& params,
                                   HomographyResult& out);

// Minimal / least-squares pieces, exposed for tests and for callers with their own loop.
// Exact 4-point DLT (Hartley-normalized). false if the sample is degenerate.
bool homography_from_4(const Eigen::Vector2d* prev4, const Eigen::Vector2d* cur4, Eigen::Matrix3d& H);
// One-sided transfer error |cur - pi(H prev)| (normalized units); +inf if H prev is at infinity.
double homography_transfer_error(const Eigen::Matrix3d& H, const Eigen::Vector2d& prev,
                                 const Eigen::Vector2d& cur);

}  // namespace kestrel::algo
