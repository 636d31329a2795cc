// Rotating desired line of sight feedforward (beyond the paper; PositionParams::
// eps_d_rotation_ff). eps_d^v is fixed in the virtual frame, which turns with the vehicle's
// yaw; in the non-yawing frame eq. (15) works in, the desired point moves at psi_dot e3 x eps_d.
// The stage subtracts ff psi_dot e3 x eps_d from the error rate (ff in [0, 1]; 0: eq. (15) as
// printed) and returns the desired point's centripetal acceleration h psi_dot^2 eps_d (exact,
// not scaled; psi_ddot neglected). psi_dot is the heading law's last yaw-rate setpoint, not the
// measured Euler yaw rate, which mixes pitch rate into yaw when rolled (q sin(phi) / cos(theta))
// and, times (k1 + k2) h, would feed the vehicle's own tilt motion back (tests/control).
#pragma once
#include <Eigen/Core>

namespace kestrel::algo {

inline void eps_d_rotation_feedforward(float ff, float yaw_rate_rps, const Eigen::Vector2f& eps_d, float h,
                                       Eigen::Vector2f& rate_err, Eigen::Vector2f& a_ff) {
  if (!(ff > 0.0f)) return;
  const float w = yaw_rate_rps;
  rate_err -= (ff * w) * Eigen::Vector2f(-eps_d.y(), eps_d.x());
  a_ff = (h * w * w) * eps_d;
}

}  // namespace kestrel::algo
