// Transform of measurements and tracks from frame k-1 to frame k by the ground-plane homography
// H = H_{k-1}^k (paper, "Transform Measurements and Tracks", Theorem 1, eqs. 10-12).
//   g(eps, H) = (H1 eps + h2) / (h3' eps + h4)                                  (eq. 10)
//   G(eps, H) = ((h3' eps + h4) H1 - (H1 eps + h2) h3') / (h3' eps + h4)^2       (eq. 12)
//   velocity  v' = G v (eq. 11), covariances  Sigma' = G Sigma G' (Theorem 1).
// Beyond the paper (first-order, same linearization): D(v) = d(G v)/d eps couples position
// uncertainty into velocity, so the full [p v] covariance moves with J = [G 0; D(v) G].
// With D = 0 (affine H, h3 = 0) these reduce exactly to Theorem 1. Double precision; no heap.
#pragma once
#include <Eigen/Core>

namespace kestrel::algo::mtt {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// Smallest allowed h3' eps + h4 (the point must stay in front of the camera).
constexpr double kMinHomographyDepth = 1e-6;

// True if H is finite, has H(2,2) far from 0 after normalization and a non-degenerate H1 block.
bool homography_usable(const Eigen::Matrix3d& H);

// Eq. 10. Returns false (out untouched) if the depth h3' eps + h4 <= kMinHomographyDepth.
bool transform_point(const Eigen::Matrix3d& H, const Vec2& eps, Vec2& out);
// Eq. 12: G at eps (valid where transform_point is).
Mat2 jacobian_G(const Eigen::Matrix3d& H, const Vec2& eps);
// D(w) = d(G(eps) w)/d eps at eps, the second-order term of the homography.
Mat2 jacobian_D(const Eigen::Matrix3d& H, const Vec2& eps, const Vec2& w);

// Measurement: position and its covariance (Theorem 1, first and third line).
bool transform_measurement(const Eigen::Matrix3d& H, Vec2& pos, Mat2& cov);

// Track state x = [p v a] (a is set to 0 and its covariance to 0: constant velocity) and its
// 6x6 covariance, with the full first-order Jacobian described above. False: behind the camera.
bool transform_state(const Eigen::Matrix3d& H, Vec6& x, Mat6& P);

// Theorem 1 exactly as printed (block-diagonal: no D terms), for comparison in tests.
bool transform_state_theorem1(const Eigen::Matrix3d& H, Vec2& p, Vec2& v, Mat2& Pp, Mat2& Pv);

}  // namespace kestrel::algo::mtt
