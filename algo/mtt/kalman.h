// Linear Kalman filter for a point target in normalized image coordinates: constant velocity
// (state [p v], white-noise acceleration) with the real dt of each scan. The state is stored in
// 6 elements [p v a] whose acceleration entries stay at exactly zero (F and Q leave them alone,
// no update reaches them). Position-only measurements z = p + r, r ~ N(0, R). Joseph-form
// covariance update. Double precision, fixed size, no heap.
#pragma once
#include <Eigen/Core>

#include "algo/mtt/frame_transform.h"
#include "algo/mtt/tracker_params.h"

namespace kestrel::algo::mtt {

// x <- F x, P <- F P F' + Q(dt, q).
void kf_predict(Vec6& x, Mat6& P, double dt_s, double q);

// Innovation nu = z - p and its covariance S = P_pp + R.
inline void kf_innovation(const Vec6& x, const Mat6& P, const Vec2& z, const Mat2& R, Vec2& nu, Mat2& S) {
  nu = z - x.segment<2>(0);
  S = P.topLeftCorner<2, 2>() + R;
}

// Squared Mahalanobis distance nu' S^-1 nu; returns a huge value if S is not positive definite.
double mahalanobis2(const Vec2& nu, const Mat2& S);

// Standard update with one measurement. False (state unchanged) if S is not positive definite.
bool kf_update(Vec6& x, Mat6& P, const Vec2& z, const Mat2& R);

// Update with a measurement of the velocity, v = v_state + r, r ~ N(0, R) (a cluster's mean
// compensated flow). False (state unchanged) if S is not positive definite.
bool kf_update_velocity(Vec6& x, Mat6& P, const Vec2& v, const Mat2& R);

}  // namespace kestrel::algo::mtt
