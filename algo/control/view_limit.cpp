#include "algo/control/view_limit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace kestrel::algo {
namespace {
constexpr float kG = 9.80665f;
constexpr float kBehind = 1e3f;  // violation of a line of sight not in front of the camera
}  // namespace

ViewLimiter::ViewLimiter(const ViewParams& p, const Eigen::Vector3f& los_n, float yaw_rad, const Eigen::Matrix3f& r_cb)
    : p_(p), los_n_(los_n), c_(std::cos(yaw_rad)), s_(std::sin(yaw_rad)), r_cb_(r_cb) {
  ok_ = p.keep_in_view && los_n.allFinite() && los_n.norm() > 1e-6f && std::isfinite(yaw_rad) && r_cb.allFinite() &&
        std::isfinite(p.margin) && std::isfinite(p.y_top);
}

float ViewLimiter::violation(const Eigen::Vector2f& a) const {
  const Eigen::Vector3f z_b = Eigen::Vector3f(-a.x(), -a.y(), kG).normalized();
  Eigen::Vector3f y_b = z_b.cross(Eigen::Vector3f(c_, s_, 0.0f));
  const float ny = y_b.norm();
  if (!(ny > 1e-6f)) return kBehind;
  y_b /= ny;
  const Eigen::Vector3f x_b = y_b.cross(z_b);
  // camera <- body <- NED: rows of R_nb^T are the body axes in NED.
  const Eigen::Vector3f los_b(x_b.dot(los_n_), y_b.dot(los_n_), z_b.dot(los_n_));
  const Eigen::Vector3f u = r_cb_ * los_b;
  if (!(u.z() > 1e-3f * u.norm())) return kBehind;
  return std::max(0.0f, (p_.y_top + p_.margin) - u.y() / u.z());
}

float ViewLimiter::scale(const Eigen::Vector2f& a) const {
  if (!ok_ || !a.allFinite()) return 1.0f;
  const float v0 = violation(Eigen::Vector2f::Zero());
  const float allowed = v0 + 1e-6f;  // level flight's violation (0 when the target is in view)
  if (violation(a) <= allowed) return 1.0f;
  float lo = 0.0f, hi = 1.0f;  // violation(lo a) <= allowed < violation(hi a)
  for (int i = 0; i < kIterations; ++i) {
    const float mid = 0.5f * (lo + hi);
    if (violation(mid * a) <= allowed) lo = mid;
    else hi = mid;
  }
  return lo;
}

}  // namespace kestrel::algo
