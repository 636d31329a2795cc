#include "algo/control/virtual_frame.h"

#include <cmath>

namespace kestrel::algo {
namespace {

bool finite(const Eigen::Matrix3f& m) { return m.allFinite(); }

bool is_rotation(const Eigen::Matrix3f& r) {
  if (!finite(r)) return false;
  const float orth = (r.transpose() * r - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff();
  return orth < 1e-3f && r.determinant() > 0.99f;
}

}  // namespace

Eigen::Matrix3f rot_z(float yaw_rad) {
  const float c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  Eigen::Matrix3f r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

Eigen::Matrix3f camera_mount_pitched_down(float pitch_rad) {
  const float c = std::cos(pitch_rad), s = std::sin(pitch_rad);
  // Columns: camera axes expressed in the body frame (r_bc).
  Eigen::Matrix3f r_bc;
  r_bc.col(0) = Eigen::Vector3f(0, 1, 0);   // x right
  r_bc.col(1) = Eigen::Vector3f(-s, 0, c);  // y down in the image (= z_c x x_c)
  r_bc.col(2) = Eigen::Vector3f(c, 0, s);   // optical axis, forward and down
  return r_bc.transpose();
}

VirtualFrameStatus virtual_from_mount(const Eigen::Matrix3f& r_cb, Eigen::Matrix3f& r_hv) {
  if (!is_rotation(r_cb)) return VirtualFrameStatus::kInvalidArgument;
  const Eigen::Matrix3f r_bc = r_cb.transpose();  // = R_c^h when the vehicle is level
  const Eigen::Vector3f e3(0, 0, 1);
  Eigen::Vector3f xv = r_bc.col(0);
  xv.z() = 0;
  Eigen::Vector3f yv;
  if (xv.norm() > 0.1f) {
    xv.normalize();
    yv = e3.cross(xv);
  } else {  // camera x axis (nearly) vertical: use the projection of camera y instead
    yv = r_bc.col(1);
    yv.z() = 0;
    yv.normalize();
    xv = yv.cross(e3);
  }
  r_hv.col(0) = xv;
  r_hv.col(1) = yv;
  r_hv.col(2) = e3;
  return VirtualFrameStatus::kOk;
}

VirtualFrameStatus compute_virtual_geometry(const Attitude& att, const Eigen::Matrix3f& r_cb,
                                            const Eigen::Matrix3f& r_hv, VirtualGeometry& out) {
  const Eigen::Vector4f qc = att.q_nb.coeffs();
  if (!qc.allFinite() || !att.rates_body.allFinite() || !r_cb.allFinite() || !r_hv.allFinite())
    return VirtualFrameStatus::kInvalidArgument;
  const float qn = qc.norm();
  if (qn < 0.5f || qn > 1.5f) return VirtualFrameStatus::kInvalidArgument;
  const Eigen::Matrix3f r_nb = Eigen::Quaternionf(qc / qn).toRotationMatrix();
  const float yaw = std::atan2(r_nb(1, 0), r_nb(0, 0));
  const Eigen::Matrix3f r_hb = rot_z(-yaw) * r_nb;  // roll and pitch only
  const float roll = std::atan2(r_hb(2, 1), r_hb(2, 2));
  const float sp = std::fmax(-1.0f, std::fmin(1.0f, -r_hb(2, 0)));
  const float pitch = std::asin(sp);
  // ZYX Euler yaw rate: psi_dot = (q sin(phi) + r cos(phi)) / cos(theta), guarded near +-90 deg.
  const Eigen::Vector3f& w = att.rates_body;
  const float cth = std::fmax(std::cos(pitch), 0.05f);
  const float yaw_rate = (w.y() * std::sin(roll) + w.z() * std::cos(roll)) / cth;
  // omega_{b/h}^b = omega_{b/n}^b - R_b^h (psi_dot e3): the body's rate relative to the heading
  // frame, which carries the virtual frame. The camera is rigid in the body, so
  // omega_{c/v}^c = r_cb omega_{b/h}^b.
  const Eigen::Vector3f w_bh = w - r_hb.transpose() * Eigen::Vector3f(0, 0, yaw_rate);
  out.r_vc = r_hv.transpose() * r_hb * r_cb.transpose();
  out.r_nv = rot_z(yaw) * r_hv;
  out.omega_cv_c = r_cb * w_bh;
  out.roll_rad = roll;
  out.pitch_rad = pitch;
  out.yaw_rad = yaw;
  out.yaw_rate_rps = yaw_rate;
  if (!out.r_vc.allFinite() || !out.omega_cv_c.allFinite() || !std::isfinite(yaw_rate))
    return VirtualFrameStatus::kInvalidArgument;
  return VirtualFrameStatus::kOk;
}

VirtualFrameStatus los_virtual(const Eigen::Matrix3f& r_vc, const Eigen::Vector3f& omega_cv_c,
                               const Eigen::Vector2f& eps_c, const Eigen::Vector2f& eps_dot_c,
                               Eigen::Vector2f& eps_v, Eigen::Vector2f& eps_dot_v, float min_depth) {
  if (!r_vc.allFinite() || !omega_cv_c.allFinite() || !eps_c.allFinite() || !eps_dot_c.allFinite())
    return VirtualFrameStatus::kInvalidArgument;
  const Eigen::Vector3f e(eps_c.x(), eps_c.y(), 1.0f);
  const Eigen::Vector3f e_dot(eps_dot_c.x(), eps_dot_c.y(), 0.0f);
  const Eigen::Vector3f u = r_vc * e;                                // eq. (13) numerator
  const Eigen::Vector3f u_dot = r_vc * (omega_cv_c.cross(e) + e_dot);  // d/dt (R_c^v eps^c)
  const float uz = u.z();
  if (!(uz >= min_depth)) return VirtualFrameStatus::kBelowHorizon;
  eps_v = u.head<2>() / uz;                                                   // eq. (13)
  eps_dot_v = (uz * u_dot.head<2>() - u.head<2>() * u_dot.z()) / (uz * uz);  // eq. (14)
  if (!eps_v.allFinite() || !eps_dot_v.allFinite()) return VirtualFrameStatus::kInvalidArgument;
  return VirtualFrameStatus::kOk;
}

}  // namespace kestrel::algo
