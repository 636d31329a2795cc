// Essential matrix between consecutive frames, eps_k^T E eps_{k-1} = 0 (the paper's Eq. 9,
// the epipolar constraint used by its M_k^moving test with threshold eta2). Minimal solver:
// the 5-point problem (Nister 2004 / Stewenius 2006 formulation): 4-dimensional null space of
// the 5x9 epipolar system, the 10 cubic constraints det(E) = 0 and 2 E E^T E - tr(E E^T) E = 0
// in 20 monomials, Gauss-Jordan elimination to the 10 degree-<=2 standard monomials and the
// 10x10 action matrix of multiplication by x, whose real eigenvectors give up to 10 solutions.
// RANSAC with adaptive iteration count on the Sampson distance, local optimization (Gauss-Newton
// on the Sampson residuals over the manifold E = [t]x R, re-scoring), and decomposition into
// (R, t) with the cheirality test on the inliers. Double precision; allocation-free.
// Capacity: kMaxCorrespondences correspondences per call.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "algo/geometry/ransac.h"

namespace kestrel::algo {

struct EssentialResult {
  GeometryStatus status = GeometryStatus::kNoConsensus;
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();  // cur^T E prev = 0, |E|_F = sqrt(2) (kOk only)
  // Relative pose from the cheirality test: X_cur = R X_prev + t, |t| = 1. pose_valid is false
  // if no decomposition put a majority of the inliers in front of both cameras.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool pose_valid = false;
  std::array<std::uint8_t, kMaxCorrespondences> inlier{};  // 1: Sampson distance <= threshold
  std::size_t num_points = 0;
  std::size_t num_inliers = 0;
  int iterations = 0;
  double inlier_rms = 0.0;  // RMS Sampson distance of the inliers, normalized units
};

// Estimates E from prev[i] <-> cur[i] (normalized coordinates). params.threshold is the Sampson
// distance threshold. On any status other than kOk, E = 0, R = I, t = 0, no inliers.
GeometryStatus estimate_essential(std::span<const Eigen::Vector2d> prev,
                                  std::span<const Eigen::Vector2d> cur, const RansacParams& params,
                                  EssentialResult& out);

// Minimal solver: up to 10 essential matrices from 5 correspondences; returns the count.
int essential_from_5(const Eigen::Vector2d* prev5, const Eigen::Vector2d* cur5,
                     std::array<Eigen::Matrix3d, 10>& Es);
// Sampson distance (first-order geometric distance, normalized units) of one correspondence.
double sampson_distance(const Eigen::Matrix3d& E, const Eigen::Vector2d& prev, const Eigen::Vector2d& cur);
// Decomposition of E into the (R, t) among the four candidates that puts the most of the
// given correspondences (mask may be null: all) in front of both cameras. Returns that count.
std::size_t decompose_essential(const Eigen::Matrix3d& E, std::span<const Eigen::Vector2d> prev,
                                std::span<const Eigen::Vector2d> cur, const std::uint8_t* mask,
                                Eigen::Matrix3d& R, Eigen::Vector3d& t);

}  // namespace kestrel::algo
