// Data that flows between the algo stages of one frame (see README "One frame's way"):
//   frontend.process(frame, t) -> FrameMotion + MeasurementScan
//   mtt.step(scan, motion)     -> TrackList
//   select.step(tracks, ...)   -> Selection
//   control.step(target, attitude, height, t) -> Setpoint
// All positions are normalized image coordinates of the CURRENT frame (x/z, y/z of the
// camera frame: x right, y down, z along the optical axis). Time is int64 nanoseconds.
// Float precision throughout (normalized coordinates are O(1)); capacities are compile-time.
#pragma once
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rtos_shim/containers/static_vector.h"

namespace kestrel::algo {

constexpr std::size_t kMaxMeasurements = 64;  // target measurements per scan
constexpr std::size_t kMaxTracks = 16;        // R-RANSAC bank size M (upper bound)

// Axis-aligned box in normalized image coordinates.
struct Box {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float width() const { return x1 - x0; }
  float height() const { return y1 - y0; }
  Eigen::Vector2f center() const { return {0.5f * (x0 + x1), 0.5f * (y0 + y1)}; }
};

// Frame-to-frame motion of the ground plane: eps_k ~ H * eps_{k-1} (normalized coordinates).
struct FrameMotion {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // H_{k-1}^k, H(2,2) = 1
  bool valid = false;                               // false: no usable homography this frame
  std::int64_t t_ns = 0;                            // capture time of frame k
  std::int64_t dt_ns = 0;                           // t_k - t_{k-1}
};

// One target measurement: a cluster of moving features (or the designated target's template match).
struct Measurement {
  Eigen::Vector2f pos = Eigen::Vector2f::Zero();   // centroid
  Eigen::Vector2f vel = Eigen::Vector2f::Zero();   // apparent velocity, H-compensated, per second
  bool vel_valid = false;                          // the source measured vel (feature clusters)
  Eigen::Matrix2f cov = Eigen::Matrix2f::Identity() * 1e-4f;  // position covariance
  Box box;                                         // extent
  std::uint16_t support = 0;                       // features (or pixels) behind it
};

struct MeasurementScan {
  std::int64_t t_ns = 0;
  rt::StaticVector<Measurement, kMaxMeasurements> z;
};

// A track as the tracker reports it.
struct TrackReport {
  std::uint32_t id = 0;        // unique, never reused; 0 while the track is not yet good
  bool good = false;
  Eigen::Vector2f pos = Eigen::Vector2f::Zero();
  Eigen::Vector2f vel = Eigen::Vector2f::Zero();  // per second
  Eigen::Matrix4f cov = Eigen::Matrix4f::Identity();  // [pos; vel] covariance
  Box box;                     // last associated extent, moved with the track
  float inlier_ratio = 0;      // fraction of window scans with an inlier
  float age_s = 0;             // lifetime
  float since_update_s = 0;    // time since the last associated measurement
  bool stationary = false;     // held where it stopped (no measurement; algo/stationary)
  // The velocity the associated measurement of THIS scan carried itself (feature clusters: the
  // mean homography-compensated flow, ground-relative, per second), not the filter's; valid
  // only on a scan that updated the track.
  Eigen::Vector2f meas_vel = Eigen::Vector2f::Zero();
  bool meas_vel_valid = false;
};

struct TrackList {
  std::int64_t t_ns = 0;
  rt::StaticVector<TrackReport, kMaxTracks> tracks;
};

// Vehicle attitude as the FCU reports it (NED world, FRD body).
struct Attitude {
  Eigen::Quaternionf q_nb = Eigen::Quaternionf::Identity();  // body -> NED
  Eigen::Vector3f rates_body = Eigen::Vector3f::Zero();      // rad/s, FRD
  std::int64_t t_ns = 0;
  bool valid = false;
};

// Height above ground (rangefinder) as the controller sees it.
struct HeightSample {
  float height_m = 0;
  std::int64_t t_ns = 0;
  bool valid = false;
};

// One tracked feature of the current frame, as the front end outputs it (Frontend::process)
// for the stages after the tracker (the stationary-target check).
struct FeatureObs {
  std::uint32_t id = 0;
  Eigen::Vector2f pos = Eigen::Vector2f::Zero();  // normalized, current frame
  bool moving = false;                            // labelled moving this frame
};

}  // namespace kestrel::algo
