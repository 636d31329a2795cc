#include "algo/mtt/kalman.h"

#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <limits>

namespace kestrel::algo::mtt {

void kf_predict(Vec6& x, Mat6& P, double dt_s, double q) {
  const double dt = dt_s;
  const double dt2 = dt * dt;
  const double dt3 = dt2 * dt;
  Mat6 F = Mat6::Identity();
  Mat6 Q = Mat6::Zero();
  for (int i = 0; i < 2; ++i) {
    const int p = i, v = 2 + i;
    F(p, v) = dt;
    Q(p, p) = q * dt3 / 3.0;
    Q(p, v) = Q(v, p) = q * dt2 / 2.0;
    Q(v, v) = q * dt;
  }
  x = F * x;
  P = F * P * F.transpose() + Q;
  P = 0.5 * (P + P.transpose());
}

double mahalanobis2(const Vec2& nu, const Mat2& S) {
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  if (!(det > 0.0) || !(S(0, 0) > 0.0)) return std::numeric_limits<double>::max();
  const double d = (S(1, 1) * nu.x() * nu.x() - (S(0, 1) + S(1, 0)) * nu.x() * nu.y() + S(0, 0) * nu.y() * nu.y()) / det;
  return d >= 0.0 ? d : std::numeric_limits<double>::max();
}

namespace {
// The gain for a measurement of the two states starting at `off` (0: position, 2: velocity).
bool gain(const Mat6& P, const Mat2& R, int off, Eigen::Matrix<double, 6, 2>& K, Mat2& S) {
  S = P.block<2, 2>(off, off) + R;
  const double det = S.determinant();
  if (!(det > 0.0) || !(S(0, 0) > 0.0)) return false;
  K = P.middleCols<2>(off) * S.inverse();
  return K.allFinite();
}

bool update_block(Vec6& x, Mat6& P, const Vec2& z, const Mat2& R, int off) {
  Eigen::Matrix<double, 6, 2> K;
  Mat2 S;
  if (!gain(P, R, off, K, S)) return false;
  x += K * (z - x.segment<2>(off));
  Mat6 IKH = Mat6::Identity();
  IKH.middleCols<2>(off) -= K;
  P = IKH * P * IKH.transpose() + K * R * K.transpose();
  P = 0.5 * (P + P.transpose());
  return true;
}
}  // namespace

bool kf_update(Vec6& x, Mat6& P, const Vec2& z, const Mat2& R) { return update_block(x, P, z, R, 0); }

bool kf_update_velocity(Vec6& x, Mat6& P, const Vec2& v, const Mat2& R) { return update_block(x, P, v, R, 2); }

}  // namespace kestrel::algo::mtt
