#include "algo/mtt/kalman.h"

#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <limits>

namespace kestrel::algo::mtt {

void kf_predict(Vec6& x, Mat6& P, double dt_s, MotionModel model, double q) {
  const double dt = dt_s;
  const double dt2 = dt * dt;
  const double dt3 = dt2 * dt;
  Mat6 F = Mat6::Identity();
  Mat6 Q = Mat6::Zero();
  for (int i = 0; i < 2; ++i) {
    const int p = i, v = 2 + i, a = 4 + i;
    F(p, v) = dt;
    if (model == MotionModel::kConstantAcceleration) {
      F(p, a) = 0.5 * dt2;
      F(v, a) = dt;
      const double dt4 = dt3 * dt, dt5 = dt4 * dt;
      Q(p, p) = q * dt5 / 20.0;
      Q(p, v) = Q(v, p) = q * dt4 / 8.0;
      Q(p, a) = Q(a, p) = q * dt3 / 6.0;
      Q(v, v) = q * dt3 / 3.0;
      Q(v, a) = Q(a, v) = q * dt2 / 2.0;
      Q(a, a) = q * dt;
    } else {
      Q(p, p) = q * dt3 / 3.0;
      Q(p, v) = Q(v, p) = q * dt2 / 2.0;
      Q(v, v) = q * dt;
    }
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

bool kf_update_pda(Vec6& x, Mat6& P, const Vec2* nus, const double* betas, int n, double beta0, const Mat2& R) {
  Eigen::Matrix<double, 6, 2> K;
  Mat2 S;
  if (!gain(P, R, 0, K, S)) return false;
  Vec2 nu = Vec2::Zero();
  Mat2 spread = Mat2::Zero();
  for (int j = 0; j < n; ++j) {
    nu += betas[j] * nus[j];
    spread += betas[j] * nus[j] * nus[j].transpose();
  }
  spread -= nu * nu.transpose();
  x += K * nu;
  Mat6 IKH = Mat6::Identity();
  IKH.leftCols<2>() -= K;
  const Mat6 Pc = IKH * P * IKH.transpose() + K * R * K.transpose();
  P = beta0 * P + (1.0 - beta0) * Pc + K * spread * K.transpose();
  P = 0.5 * (P + P.transpose());
  return true;
}

}  // namespace kestrel::algo::mtt
