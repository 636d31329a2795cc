#include "algo/camera/camera_model.h"

#include <cmath>

#include <Eigen/LU>

namespace kestrel::algo {

CameraIntrinsics intrinsics_from_hfov(int width, int height, double hfov_deg) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * 3.14159265358979323846 / 180.0);
  k.fx = k.fy = f;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

CameraStatus CameraModel::init(const CameraIntrinsics& k) {
  valid_ = false;
  bool finite = std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy);
  for (double d : k.dist) finite = finite && std::isfinite(d);
  if (!finite || k.width <= 0 || k.height <= 0 || k.fx <= 0 || k.fy <= 0) return CameraStatus::kInvalid;
  k_ = k;
  distorted_ = false;
  for (double d : k.dist) distorted_ = distorted_ || d != 0.0;
  valid_ = true;
  return CameraStatus::kOk;
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& n) const {
  const double k1 = k_.dist[0], k2 = k_.dist[1], p1 = k_.dist[2], p2 = k_.dist[3], k3 = k_.dist[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

CameraStatus CameraModel::undistort(const Eigen::Vector2d& nd, Eigen::Vector2d& n) const {
  if (!valid_ || !nd.allFinite()) return CameraStatus::kInvalid;
  if (!distorted_) {
    n = nd;
    return CameraStatus::kOk;
  }
  // Newton's method on distort(n) = nd, started at n = nd; quadratic convergence even at the
  // corners of a wide lens, where plain fixed-point iteration needs many steps.
  const double k1 = k_.dist[0], k2 = k_.dist[1], p1 = k_.dist[2], p2 = k_.dist[3], k3 = k_.dist[4];
  Eigen::Vector2d x = nd;
  for (int i = 0; i < kMaxUndistortIterations; ++i) {
    const Eigen::Vector2d r = distort(x) - nd;
    if (r.squaredNorm() < 1e-20) break;
    const double r2 = x.squaredNorm();
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dr = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2 * x.x() * x.x() * dr + 2 * p1 * x.y() + 6 * p2 * x.x();
    J(0, 1) = 2 * x.x() * x.y() * dr + 2 * p1 * x.x() + 2 * p2 * x.y();
    J(1, 0) = 2 * x.x() * x.y() * dr + 2 * p1 * x.x() + 2 * p2 * x.y();
    J(1, 1) = radial + 2 * x.y() * x.y() * dr + 6 * p1 * x.y() + 2 * p2 * x.x();
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) return CameraStatus::kNotConverged;
    x -= J.inverse() * r;
    if (!x.allFinite()) return CameraStatus::kNotConverged;
  }
  if ((distort(x) - nd).squaredNorm() > 1e-20) return CameraStatus::kNotConverged;
  n = x;
  return CameraStatus::kOk;
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector2d& n) const {
  const Eigen::Vector2d d = distorted_ ? distort(n) : n;
  return {k_.fx * d.x() + k_.cx, k_.fy * d.y() + k_.cy};
}

CameraStatus CameraModel::unproject(const Eigen::Vector2d& px, Eigen::Vector2d& n) const {
  if (!valid_ || !px.allFinite()) return CameraStatus::kInvalid;
  const Eigen::Vector2d nd((px.x() - k_.cx) / k_.fx, (px.y() - k_.cy) / k_.fy);
  return undistort(nd, n);
}

bool CameraModel::in_image(const Eigen::Vector2d& px, double margin) const {
  return px.x() >= margin && px.y() >= margin && px.x() <= k_.width - 1 - margin && px.y() <= k_.height - 1 - margin;
}

}  // namespace kestrel::algo
