// Keep-in-view acceleration limit (beyond the paper). The camera is fixed to the body, so the
// tilt that produces a horizontal acceleration also turns the camera: a multirotor pitches
// nose-down by atan(a/g) to accelerate forward, and a target ahead moves up in the image by
// about that angle. Eq. (15) knows nothing of the field of view, so a saturated chase (a
// target accelerating away) pitches the car out of the top of the image, loses it, brakes in
// the hold, finds it and pitches again.
// ViewLimiter predicts the attitude a commanded acceleration a (NED, horizontal) produces at
// the current yaw (thrust along (a_x, a_y, -g), so body z = (-a_x, -a_y, g)/|.|) and the
// target's normalized image position under it (its line of sight in NED is fixed for the
// step). scale(a) returns the largest s in [0, 1] such that s a keeps the target at least
// `margin` below the top edge of the image; if it is above that line even in level flight,
// such that s a puts it no higher than level flight would (a tilt that only makes it worse is
// refused, one that brings it back is kept). Bisection, fixed iterations.
// Only the top edge is guarded, by design: the first version kept the target inside the whole
// image rectangle, and refused the nose-up braking that moves a target down towards the bottom
// edge, and the vehicle overran a stopping car. An overrun loses the target under the vehicle
// anyway.
// Ignored: the vertical acceleration (thrust magnitude, not direction), the attitude loop's lag
// and the target's motion during it. Pure computation, no allocation.
#pragma once
#include <Eigen/Core>

namespace kestrel::algo {

struct ViewParams {
  bool keep_in_view = false;
  // Undistorted normalized y (down) of the image's top edge, set by the application from the
  // calibration (the lowest point of the undistorted top border).
  float y_top = -0.52f;
  float margin = 0.1f;  // normalized; kept between the target's centre and the top edge
};

class ViewLimiter {
 public:
  static constexpr int kIterations = 12;  // bisection steps: s to 1/4096
  // los_n: line of sight to the target in NED (any length, pointing at the target); yaw_rad:
  // the heading kept during the step; r_cb: mount, body -> camera. Invalid input: scale() = 1.
  ViewLimiter(const ViewParams& p, const Eigen::Vector3f& los_n, float yaw_rad, const Eigen::Matrix3f& r_cb);
  // How far the target's image point lies above y_top + margin under the attitude for
  // horizontal acceleration a (0 below it; large if it is behind the camera).
  float violation(const Eigen::Vector2f& a_ned) const;
  float scale(const Eigen::Vector2f& a_ned) const;

 private:
  ViewParams p_;
  Eigen::Vector3f los_n_;
  float c_ = 1, s_ = 0;
  Eigen::Matrix3f r_cb_;
  bool ok_ = false;
};

}  // namespace kestrel::algo
