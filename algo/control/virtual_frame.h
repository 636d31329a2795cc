// Virtual camera frame (paper "Target-Following Controller", eqs. 13-14, Fig. 8).
// The virtual camera looks straight down (z_v = e3 = NED down) and keeps the vehicle's yaw;
// its x/y axes are the horizontal projections of the camera's x/y axes when the vehicle is
// level. It therefore depends on the roll and pitch of the vehicle and on the camera mount
// only: R_c^v = R_h^v^T * R_b^h(roll, pitch) * R_c^b, with h the heading ("vehicle-1") frame
// (NED rotated by yaw). Rotation virtual -> NED is R_n^v = Rz(yaw) * R_h^v.
// eq. (13): eps^v = R_c^v eps^c / (e3' R_c^v eps^c)  (line of sight, invariant to roll/pitch).
// eq. (14): the time derivative of (13) including omega_{c/v} (the camera's angular velocity
// relative to the virtual frame = body rates minus the yaw rate about e3). NOTE the printed
// eq. (14) has eps_dot^c in its first factor; the derivative of u/(e3'u) is
// ((e3'u) I - u e3') u_dot / (e3'u)^2 with u = R eps^c and u_dot = R(omega x eps^c + eps_dot^c),
// which is what is implemented (checked against a finite difference in tests/control).
// Conventions: NED world, FRD body, camera x right / y down / z optical axis. A mount is given
// as r_cb, the rotation body -> camera: v_c = r_cb * v_b. Float precision. No capacity limits,
// no allocation.
#pragma once
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "algo/types/types.h"

namespace kestrel::algo {

// Mount of a camera looking forward and pitched down by pitch_rad (0: forward, pi/2: straight
// down); returns r_cb (body -> camera). Default Kestrel mount: pitched 45 deg down.
Eigen::Matrix3f camera_mount_pitched_down(float pitch_rad);

enum class VirtualFrameStatus : std::uint8_t {
  kOk = 0,
  kInvalidArgument,  // non-finite input or non-rotation mount
  kBelowHorizon,     // line of sight not below the camera's horizontal plane (e3'u too small)
};

// The fixed part of the virtual frame for a mount: R_h^v (virtual -> heading frame).
// Fails only if the mount is not a rotation.
VirtualFrameStatus virtual_from_mount(const Eigen::Matrix3f& r_cb, Eigen::Matrix3f& r_hv);

// Roll/pitch/yaw decomposition of the attitude (ZYX), and the per-step geometry the
// controller needs.
struct VirtualGeometry {
  Eigen::Matrix3f r_vc = Eigen::Matrix3f::Identity();  // camera -> virtual
  Eigen::Matrix3f r_nv = Eigen::Matrix3f::Identity();  // virtual -> NED (Rz(yaw) R_h^v)
  Eigen::Vector3f omega_cv_c = Eigen::Vector3f::Zero();  // omega_{c/v} in camera frame, rad/s
  float roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  float yaw_rate_rps = 0;  // Euler yaw rate (NED)
};

// Builds R_c^v, R_n^v and omega_{c/v}^c from the attitude (q_nb, body rates) and the mount.
// r_hv must come from virtual_from_mount(r_cb).
VirtualFrameStatus compute_virtual_geometry(const Attitude& att, const Eigen::Matrix3f& r_cb,
                                            const Eigen::Matrix3f& r_hv, VirtualGeometry& out);

// eq. (13) and eq. (14). eps_c, eps_dot_c: normalized image position and rate (per second) of
// the target in the camera frame. Outputs are the x/y components in the virtual frame
// (the third components are 1 and 0). min_depth: smallest accepted e3' R eps^c.
VirtualFrameStatus los_virtual(const Eigen::Matrix3f& r_vc, const Eigen::Vector3f& omega_cv_c,
                               const Eigen::Vector2f& eps_c, const Eigen::Vector2f& eps_dot_c,
                               Eigen::Vector2f& eps_v, Eigen::Vector2f& eps_dot_v,
                               float min_depth = 0.05f);

// Heading-frame rotation Rz(yaw).
Eigen::Matrix3f rot_z(float yaw_rad);

}  // namespace kestrel::algo
