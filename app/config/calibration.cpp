#include "app/config/calibration.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/core.hpp>

namespace kestrel::app {
namespace {

// rows x cols numbers of a matrix node: OpenCV's !!opencv-matrix (rows, cols, dt, data) and
// ROS camera_calibration's plain mapping (rows, cols, data) alike.
bool read_matrix(const cv::FileNode& n, int& rows, int& cols, std::vector<double>& data) {
  if (n.empty() || !n.isMap()) return false;
  const cv::FileNode r = n["rows"], c = n["cols"], d = n["data"];
  if (!r.isInt() || !c.isInt() || !d.isSeq()) return false;
  rows = static_cast<int>(r);
  cols = static_cast<int>(c);
  if (rows <= 0 || cols <= 0 || static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) != d.size()) return false;
  data.clear();
  for (auto it = d.begin(); it != d.end(); ++it) {
    if (!(*it).isReal() && !(*it).isInt()) return false;
    data.push_back(static_cast<double>(*it));
  }
  return true;
}

// cv::FileStorage wants a "%YAML:1.0" first line; ROS writes plain YAML without it.
std::string with_yaml_header(const std::string& text) {
  std::size_t i = 0;
  while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' || text[i] == '\r')) ++i;
  if (text.compare(i, 5, "%YAML") == 0 || text.compare(i, 1, "<") == 0) return text;  // OpenCV YAML, XML
  return "%YAML:1.0\n---\n" + text;
}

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
  const std::string where = "calibration '" + path + "': ";
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      err = where + "cannot open the file";
      return false;
    }
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    cv::FileStorage fs(with_yaml_header(text), cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) {
      err = where + "cannot parse the file";
      return false;
    }
    algo::CameraIntrinsics k;
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (w.empty() || h.empty() || !w.isInt() || !h.isInt()) {
      err = where + "image_width and image_height must be integers";
      return false;
    }
    k.width = static_cast<int>(w);
    k.height = static_cast<int>(h);
    int rows = 0, cols = 0;
    std::vector<double> K;
    if (!read_matrix(fs["camera_matrix"], rows, cols, K) || rows != 3 || cols != 3) {
      err = where + "camera_matrix must be a 3x3 matrix (rows, cols, data)";
      return false;
    }
    k.fx = K[0];
    k.fy = K[4];
    k.cx = K[2];
    k.cy = K[5];
    if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
          std::isfinite(k.cy))) {
      err = where + "camera_matrix focal lengths fx, fy must be positive and finite (fx " + std::to_string(k.fx) +
            ", fy " + std::to_string(k.fy) + ")";
      return false;
    }
    if (std::abs(K[1]) > 1e-9 * std::abs(k.fx)) {
      err = where + "camera_matrix has a non-zero skew, which Kestrel does not model";
      return false;
    }
    // distortion_model (ROS): plumb_bob = k1 k2 p1 p2 k3; rational_polynomial adds k4 k5 k6 in
    // the denominator, which Kestrel's Brown-Conrady model takes only when they are zero;
    // equidistant (fisheye) is a different projection altogether. Without the key (OpenCV's
    // files) the coefficients are OpenCV's k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]].
    std::string model;
    if (const cv::FileNode m = fs["distortion_model"]; !m.empty()) {
      if (!m.isString()) {
        err = where + "distortion_model must be a string";
        return false;
      }
      model = static_cast<std::string>(m);
      if (model == "equidistant" || model == "fisheye" || model == "kannala_brandt") {
        err = where + "distortion_model '" + model +
              "' (fisheye) is not supported: Kestrel models the pinhole + Brown-Conrady lens (plumb_bob); "
              "calibrate with the plumb_bob model";
        return false;
      }
      if (model != "plumb_bob" && model != "rational_polynomial") {
        err = where + "distortion_model '" + model + "' is not one of plumb_bob | rational_polynomial";
        return false;
      }
    }
    std::vector<double> D;
    if (const cv::FileNode d = fs["distortion_coefficients"]; !d.empty()) {
      if (!read_matrix(d, rows, cols, D) || (rows != 1 && cols != 1)) {
        err = where + "distortion_coefficients must be a 1xN or Nx1 matrix";
        return false;
      }
      const int n = static_cast<int>(D.size());
      const bool ok_n = model == "plumb_bob"             ? (n == 4 || n == 5)
                        : model == "rational_polynomial" ? n == 8
                                                         : (n == 4 || n == 5 || n == 8 || n == 12 || n == 14);
      if (!ok_n) {
        err = where + "distortion_coefficients has " + std::to_string(n) + " terms (expected " +
              (model == "plumb_bob" ? "5" : model == "rational_polynomial" ? "8" : "4, 5, 8, 12 or 14") + ")";
        return false;
      }
      for (int i = 0; i < n; ++i) {
        if (!std::isfinite(D[static_cast<std::size_t>(i)])) {
          err = where + "distortion term " + std::to_string(i) + " is not a finite number";
          return false;
        }
        if (i < 5) {
          k.dist[static_cast<std::size_t>(i)] = D[static_cast<std::size_t>(i)];
        } else if (D[static_cast<std::size_t>(i)] != 0.0) {
          err = where + "distortion term " + std::to_string(i) + " is non-zero" +
                (model == "rational_polynomial" ? " (rational_polynomial k4..k6)" : "") +
                "; Kestrel models k1 k2 p1 p2 k3 only: calibrate with the 5-term (plumb_bob) model";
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
      err = where + "sizes and focal lengths must be positive and finite";
      return false;
    }
    out = k;
    return true;
  } catch (const cv::Exception& e) {
    err = where + e.what();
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
