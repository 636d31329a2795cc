#include "app/config/calibration.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

namespace kestrel::app {
namespace {

// The radial distortion must map the undistorted radius onto the image's distorted radius
// (at the farthest corner) one-to-one and within a factor of 10: r_d(r) = r (1 + k1 r^2 +
// k2 r^4 + k3 r^6) increasing on [0, R] with r_d(R) = corner radius, R within 0.1 .. 10 times
// the corner radius. Tangential terms must be below 1. Otherwise undistortion is ambiguous or
// the field of view absurd (a coefficient of 1e30 puts the whole image inside 1e-10 rad).
bool plausible_distortion(const algo::CameraIntrinsics& k, std::string& why) {
  for (double d : k.dist) {
    if (!std::isfinite(d)) {
      why = "a distortion coefficient is not finite";
      return false;
    }
  }
  if (std::abs(k.dist[2]) >= 1 || std::abs(k.dist[3]) >= 1) {
    why = "tangential terms p1 p2 must be below 1 in magnitude";
    return false;
  }
  double corner = 0;
  for (double x : {0.0, static_cast<double>(k.width)}) {
    for (double y : {0.0, static_cast<double>(k.height)}) {
      corner = std::max(corner, std::hypot((x - k.cx) / k.fx, (y - k.cy) / k.fy));
    }
  }
  const double k1 = k.dist[0], k2 = k.dist[1], k3 = k.dist[4];
  const int steps = 10000;
  const double dr = 10 * corner / steps;
  double prev = 0;
  for (int i = 1; i <= steps; ++i) {
    const double r = i * dr, r2 = r * r;
    const double rd = r * (1 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    if (!(rd > prev)) {
      why = "radial distortion folds over inside the image (not one-to-one)";
      return false;
    }
    if (rd >= corner) {
      if (r < 0.1 * corner) {
        why = "radial distortion squeezes the image corner to a tenth of its radius or less";
        return false;
      }
      return true;
    }
    prev = rd;
  }
  why = "radial distortion stretches the image corner beyond ten times its radius";
  return false;
}

}  // namespace

bool load_calibration(const std::string& path, algo::CameraIntrinsics& out, std::string& err) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) {
      err = "calibration '" + path + "': cannot open or parse the file";
      return false;
    }
    algo::CameraIntrinsics k;
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (w.empty() || h.empty() || !w.isInt() || !h.isInt()) {
      err = "calibration '" + path + "': image_width and image_height must be integers";
      return false;
    }
    k.width = static_cast<int>(w);
    k.height = static_cast<int>(h);
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    if (K.rows != 3 || K.cols != 3) {
      err = "calibration '" + path + "': camera_matrix must be a 3x3 opencv-matrix";
      return false;
    }
    K.convertTo(K, CV_64F);
    k.fx = K.at<double>(0, 0);
    k.fy = K.at<double>(1, 1);
    k.cx = K.at<double>(0, 2);
    k.cy = K.at<double>(1, 2);
    if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
          std::isfinite(k.cy))) {
      err = "calibration '" + path + "': camera_matrix focal lengths fx, fy must be positive and finite (fx " +
            std::to_string(k.fx) + ", fy " + std::to_string(k.fy) + ")";
      return false;
    }
    if (std::abs(K.at<double>(0, 1)) > 1e-9 * k.fx) {
      err = "calibration '" + path + "': camera_matrix has a non-zero skew, which Kestrel does not model";
      return false;
    }
    if (!D.empty()) {
      if (D.rows != 1 && D.cols != 1) {
        err = "calibration '" + path + "': distortion_coefficients must be a 1xN or Nx1 matrix";
        return false;
      }
      D = D.reshape(1, 1);
      D.convertTo(D, CV_64F);
      const int n = D.cols;
      if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
        err = "calibration '" + path + "': distortion_coefficients has " + std::to_string(n) +
              " terms (expected 4, 5, 8, 12 or 14)";
        return false;
      }
      for (int i = 0; i < n; ++i) {
        const double v = D.at<double>(0, i);
        if (i < 5) {
          k.dist[static_cast<std::size_t>(i)] = v;
        } else if (v != 0.0) {
          err = "calibration '" + path + "': distortion term " + std::to_string(i) +
                " is non-zero; Kestrel models k1 k2 p1 p2 k3 only";
          return false;
        }
      }
    }
    std::string why;
    if (k.width > 0 && k.height > 0 && !plausible_distortion(k, why)) {
      err = "calibration '" + path + "': distortion_coefficients: " + why;
      return false;
    }
    algo::CameraModel m;
    if (m.init(k) != algo::CameraStatus::kOk) {
      err = "calibration '" + path + "': sizes and focal lengths must be positive and finite";
      return false;
    }
    out = k;
    return true;
  } catch (const cv::Exception& e) {
    err = "calibration '" + path + "': " + e.what();
    return false;
  }
}

bool check_calibration_size(const algo::CameraIntrinsics& k, int width, int height, std::string& err) {
  if (k.width == width && k.height == height) return true;
  err = "calibration is for " + std::to_string(k.width) + "x" + std::to_string(k.height) + " but the camera delivers " +
        std::to_string(width) + "x" + std::to_string(height);
  return false;
}

}  // namespace kestrel::app
