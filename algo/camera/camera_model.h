// Camera model: pinhole + Brown-Conrady radial-tangential distortion (OpenCV's 5-parameter
// model k1, k2, p1, p2, k3), pixel <-> normalized image coordinates.
//
//   normalized (x, y) = (X/Z, Y/Z) in the camera frame (x right, y down, z optical axis)
//   distort:   r2 = x^2 + y^2, radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//              xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//              yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   pixel:     u = fx xd + cx, v = fy yd + cy
// Undistortion (pixel -> normalized) inverts the distortion by Newton's method started at the
// distorted point (OpenCV's undistortPoints lives in calib3d and is not used), with a residual
// test; it reports kNotConverged instead of returning a wrong point.
// Double precision: it is called per feature and per pixel only at init (maps), never in a
// tight inner loop where float would matter.
#pragma once
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace kestrel::algo {

enum class CameraStatus : std::uint8_t { kOk, kInvalid, kNotConverged, kOutOfImage };

struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3 (OpenCV order)
};

// A distortion-free camera with the given horizontal field of view, principal point at the
// centre: the documented default when no calibration file is given.
CameraIntrinsics intrinsics_from_hfov(int width, int height, double hfov_deg);

class CameraModel {
 public:
  static constexpr int kMaxUndistortIterations = 20;

  CameraModel() = default;
  // kInvalid for non-positive size or focal length or non-finite values.
  CameraStatus init(const CameraIntrinsics& k);
  bool valid() const { return valid_; }
  const CameraIntrinsics& intrinsics() const { return k_; }

  // Normalized undistorted -> distorted normalized (no intrinsics).
  Eigen::Vector2d distort(const Eigen::Vector2d& n) const;
  // Distorted normalized -> undistorted normalized by Newton iteration; kNotConverged if the
  // residual stays above 1e-10 (normalized) after kMaxUndistortIterations or the Jacobian is singular.
  CameraStatus undistort(const Eigen::Vector2d& nd, Eigen::Vector2d& n) const;

  Eigen::Vector2d project(const Eigen::Vector2d& n) const;  // normalized -> pixel
  CameraStatus unproject(const Eigen::Vector2d& px, Eigen::Vector2d& n) const;  // pixel -> normalized
  bool in_image(const Eigen::Vector2d& px, double margin = 0) const;
  bool has_distortion() const { return distorted_; }

  // Pixel scale: normalized units per pixel (1/fx), for thresholds given in pixels.
  double normalized_per_pixel() const { return 1.0 / k_.fx; }

 private:
  CameraIntrinsics k_{};
  bool valid_ = false;
  bool distorted_ = false;
};

}  // namespace kestrel::algo
