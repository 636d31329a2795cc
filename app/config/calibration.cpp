#include "app/config/calibration.h"

#include <cmath>
#include <opencv2/core.hpp>

namespace kestrel::app {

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
