// Camera calibration in OpenCV's calibration file format (what calibrateCamera samples and
// ROS camera_calibration's OpenCV export write): YAML or XML read with cv::FileStorage, keys
//   image_width, image_height            (int)
//   camera_matrix                         (opencv-matrix 3x3: fx 0 cx; 0 fy cy; 0 0 1)
//   distortion_coefficients               (opencv-matrix 1xN or Nx1, N = 4, 5, 8, 12 or 14;
//                                          k1 k2 p1 p2 [k3 [k4 k5 k6 ...]]; the rational and
//                                          thin-prism terms must be zero: Kestrel's model is 5-term)
// Errors come back as false plus a message naming the file and the key.
#pragma once
#include <string>

#include "algo/camera/camera_model.h"

namespace kestrel::app {

bool load_calibration(const std::string& path, algo::CameraIntrinsics& out, std::string& err);

// Checks a calibration against the frame size a camera delivers; false + message if they differ.
bool check_calibration_size(const algo::CameraIntrinsics& k, int width, int height, std::string& err);

}  // namespace kestrel::app
