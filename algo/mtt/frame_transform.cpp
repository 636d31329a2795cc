#include "algo/mtt/frame_transform.h"

#include <Eigen/LU>
#include <cmath>

namespace kestrel::algo::mtt {

bool homography_usable(const Eigen::Matrix3d& H) {
  if (!H.allFinite()) return false;
  const double scale = H.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if (std::abs(H(2, 2)) < 1e-9 * scale) return false;
  const double det = H.determinant() / (scale * scale * scale);
  if (!(std::abs(det) > 1e-12)) return false;
  const double det1 = H.topLeftCorner<2, 2>().determinant() / (scale * scale);
  return std::abs(det1) > 1e-9;
}

bool transform_point(const Eigen::Matrix3d& H, const Vec2& eps, Vec2& out) {
  const double den = H(2, 0) * eps.x() + H(2, 1) * eps.y() + H(2, 2);
  if (!(den > kMinHomographyDepth)) return false;
  const Vec2 num = H.topLeftCorner<2, 2>() * eps + H.topRightCorner<2, 1>();
  out = num / den;
  return out.allFinite();
}

Mat2 jacobian_G(const Eigen::Matrix3d& H, const Vec2& eps) {
  const Mat2 H1 = H.topLeftCorner<2, 2>();
  const Vec2 h3 = H.bottomLeftCorner<1, 2>().transpose();
  const double den = h3.dot(eps) + H(2, 2);
  const Vec2 num = H1 * eps + H.topRightCorner<2, 1>();
  return (den * H1 - num * h3.transpose()) / (den * den);
}

Mat2 jacobian_D(const Eigen::Matrix3d& H, const Vec2& eps, const Vec2& w) {
  // G w = H1 w / den - num (h3'w) / den^2, with den = h3'eps + h4, num = H1 eps + h2:
  // d/d eps = -(H1 w) h3' / den^2 - (h3'w) H1 / den^2 + 2 (h3'w) num h3' / den^3.
  const Mat2 H1 = H.topLeftCorner<2, 2>();
  const Vec2 h3 = H.bottomLeftCorner<1, 2>().transpose();
  const double den = h3.dot(eps) + H(2, 2);
  const Vec2 num = H1 * eps + H.topRightCorner<2, 1>();
  const double s = h3.dot(w);
  const double d2 = den * den;
  return -(H1 * w) * h3.transpose() / d2 - s * H1 / d2 + 2.0 * s * num * h3.transpose() / (d2 * den);
}

bool transform_measurement(const Eigen::Matrix3d& H, Vec2& pos, Mat2& cov) {
  Vec2 out;
  if (!transform_point(H, pos, out)) return false;
  const Mat2 G = jacobian_G(H, pos);
  cov = G * cov * G.transpose();
  cov = 0.5 * (cov + cov.transpose());
  pos = out;
  return cov.allFinite();
}

bool transform_state(const Eigen::Matrix3d& H, Vec6& x, Mat6& P) {
  const Vec2 p = x.segment<2>(0);
  const Vec2 v = x.segment<2>(2);
  Vec2 p_new;
  if (!transform_point(H, p, p_new)) return false;
  const Mat2 G = jacobian_G(H, p);
  const Mat2 Dv = jacobian_D(H, p, v);
  Mat6 J = Mat6::Zero();
  J.block<2, 2>(0, 0) = G;
  J.block<2, 2>(2, 0) = Dv;
  J.block<2, 2>(2, 2) = G;
  Vec6 xn = Vec6::Zero();
  xn.segment<2>(0) = p_new;
  xn.segment<2>(2) = G * v;
  Mat6 Pn = J * P * J.transpose();
  Pn = 0.5 * (Pn + Pn.transpose());
  if (!xn.allFinite() || !Pn.allFinite()) return false;
  x = xn;
  P = Pn;
  return true;
}

bool transform_state_theorem1(const Eigen::Matrix3d& H, Vec2& p, Vec2& v, Mat2& Pp, Mat2& Pv) {
  Vec2 p_new;
  if (!transform_point(H, p, p_new)) return false;
  const Mat2 G = jacobian_G(H, p);
  v = G * v;
  Pp = G * Pp * G.transpose();
  Pv = G * Pv * G.transpose();
  p = p_new;
  return true;
}

}  // namespace kestrel::algo::mtt
