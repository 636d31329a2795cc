// Camera calibration files: OpenCV's format (what calibrateCamera samples write; YAML or XML,
// camera_matrix / distortion_coefficients as !!opencv-matrix) and ROS camera_calibration's
// ost.yaml (plain YAML without the %YAML header; rows / cols / data mappings; distortion_model).
// Keys:
//   image_width, image_height            (int)
//   camera_matrix                         (3x3: fx 0 cx; 0 fy cy; 0 0 1)
//   distortion_coefficients               (1xN or Nx1: k1 k2 p1 p2 [k3 [k4 k5 k6 ...]]; Kestrel's
//                                          model is 5-term Brown-Conrady: higher terms must be 0)
//   distortion_model (ROS, optional)      plumb_bob (5 terms) | rational_polynomial (8 terms,
//                                          k4..k6 must be 0); equidistant (fisheye) is refused
// Errors come back as false plus a message naming the file and the key.
#pragma once
#include <string>

#include "algo/camera/camera_model.h"

namespace kestrel::app {

bool load_calibration(const std::string& path, algo::CameraIntrinsics& out, std::string& err);

// Checks a calibration against the frame size a camera delivers; false + message if they differ.
bool check_calibration_size(const algo::CameraIntrinsics& k, int width, int height, std::string& err);

}  // namespace kestrel::app
