// Camera renderer for kestrel-sim (imgproc only, no calib3d). A body-mounted pinhole +
// Brown-Conrady camera (algo/camera/camera_model.h), pitched down by the mount angle (45 deg by
// default, as in the paper's experiment). Ground: per-pixel ray / ground-plane intersection
// from a precomputed table of undistorted rays (so lens distortion is exact), sampled
// bilinearly from the ground texture in the same loop (cv::remap allocates per call). Structure and targets: painter's algorithm over whole
// objects (far to near), visible faces of each convex box projected (near-plane clipped,
// distorted vertices) and scan-filled (own convex fill: cv::fillConvexPoly allocates); tree canopies as projected discs
// with leaf blobs. Then exposure (gain/offset LUT), additive Gaussian sensor noise from a
// precomputed noise bank (a random offset per frame), optional box motion blur. Output: 8-bit
// grey (the camera frame) and optionally BGR (for the annotated video).
// Capacity: kMaxPolyVerts vertices per clipped face; objects as in world.h. All buffers are
// allocated in init(); render() does not allocate (except optional motion blur inside OpenCV).
#pragma once
#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "hal/sim/sim_rng.h"
#include "hal/sim/world.h"

namespace kestrel::hal::sim {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Camera mounting on the body (FRD). Camera axes: x right, y down, z optical axis.
struct CameraMount {
  double pitch_down_rad = 45.0 * kDegToRad;  // optical axis below the body x axis
  double yaw_rad = 0;                        // optical axis to the right of the body x axis
  double roll_rad = 0;                       // about the optical axis
  Eigen::Vector3d offset_b = Eigen::Vector3d::Zero();  // camera centre in body, m
  Eigen::Matrix3d R_bc() const;  // camera -> body
};

struct RenderOptions {
  double noise_sigma = 2.0;    // grey levels (bank is built with this value in init())
  double gain = 1.0;           // exposure: out = gain * in + bias
  double bias = 0.0;
  int blur_px = 0;             // motion blur box length (0/1: none)
  bool blur_vertical = false;  // blur along image y instead of x
  bool colour = false;         // also fill the BGR image
  int hidden_target = -1;      // target index not drawn (occlusion fault)
  // Objects (structures, targets, canopies) drawn with coverage-weighted edges instead of
  // whole pixels (renderer.cpp, fill_rows): sub-pixel motion of an object shows as it does on
  // a real sensor. Off, an object moves in whole-pixel steps.
  bool antialias = false;
};

class Renderer {
 public:
  static constexpr int kMaxPolyVerts = 12;

  // Allocates every buffer; kInvalid if the camera model is not valid.
  algo::CameraStatus init(const algo::CameraModel& cam, const CameraMount& mount, double noise_sigma,
                          std::uint64_t seed);
  // Renders the view of a vehicle at p_n (NED) with attitude q_nb.
  void render(const World& world, const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb,
              const RenderOptions& opt);

  const cv::Mat& grey() const { return out_; }   // CV_8UC1, the camera frame
  const cv::Mat& clean() const { return grey_; } // before exposure/noise/blur
  const cv::Mat& bgr() const { return bgr_; }    // CV_8UC3 when RenderOptions::colour
  const algo::CameraModel& camera() const { return cam_; }
  const CameraMount& mount() const { return mount_; }

  // Camera pose for a vehicle pose: R_nc (camera -> NED) and the camera centre.
  void camera_pose(const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb, Eigen::Matrix3d& R_nc,
                   Eigen::Vector3d& c_n) const;
  // Projects a world point: normalized undistorted coordinates and pixel; false if behind the
  // camera (z <= 0.05 m).
  bool project(const Eigen::Vector3d& X_n, const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb,
               Eigen::Vector2d& eps, Eigen::Vector2d& px) const;

 private:
  struct Poly {
    std::array<Eigen::Vector3d, kMaxPolyVerts> v;
    int n = 0;
  };
  void draw_box(const GroundBox& b, std::uint8_t grey, const std::array<std::uint8_t, 3>& bgr, int pattern,
                bool colour);
  void draw_face(const Eigen::Vector3d* quad, std::uint8_t grey, const std::array<std::uint8_t, 3>& bgr,
                 bool colour);
  void draw_disc(const Eigen::Vector3d& c_world, double r, std::uint8_t grey, const std::array<std::uint8_t, 3>& bgr,
                 bool colour);
  Eigen::Vector2d to_pixel(const Eigen::Vector3d& pc) const;  // camera-frame point -> pixel

  algo::CameraModel cam_;
  CameraMount mount_;
  Eigen::Matrix3d R_bc_ = Eigen::Matrix3d::Identity();
  cv::Mat rays_;   // CV_32FC2: undistorted normalized (x, y) per pixel
  cv::Mat grey_, out_, bgr_, tmp_;
  std::array<std::uint8_t, 256> lut_{};
  bool aa_ = false;  // RenderOptions::antialias of the frame being drawn
  cv::Mat noise_;  // CV_16S bank, 1 x (W*H + kNoiseSlack)
  SimRng rng_;
  double r_max_ = 2.0;  // normalized radius beyond which vertices skip the distortion polynomial
  // Per-frame camera pose.
  Eigen::Matrix3d R_cn_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d c_n_ = Eigen::Vector3d::Zero();
  struct DepthKey {
    float d;
    std::uint16_t i;
  };
  std::array<DepthKey, kMaxStructures + kMaxTargets> order_{};
};

}  // namespace kestrel::hal::sim
