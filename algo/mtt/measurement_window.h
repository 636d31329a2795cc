// Sliding window of the last N measurement scans (R-RANSAC's measurement history), stored
// structure-of-arrays per scan so that RANSAC's inlier test vectorizes. Every stored measurement
// keeps its position, covariance and inverse covariance in the CURRENT frame: each new frame
// moves all of them by H_{k-1}^k (Theorem 1, see frame_transform.h). A measurement associated
// to a track (or consumed by a new track) is flagged `used` and no longer takes part in track
// initialization; the rest stay available until their scan leaves the window.
// Capacity: kMaxWindowScans scans x kMaxScanMeasurements measurements (~40 kB, inside the object).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "algo/mtt/frame_transform.h"
#include "algo/mtt/tracker_params.h"

namespace kestrel::algo::mtt {

struct WindowScan {
  std::int64_t t_ns = 0;
  std::uint32_t n = 0;        // stored measurements
  std::uint32_t n_free = 0;   // of which not used
  alignas(32) std::array<float, kMaxScanMeasurements> x{}, y{};
  alignas(32) std::array<float, kMaxScanMeasurements> cxx{}, cxy{}, cyy{};  // covariance
  alignas(32) std::array<float, kMaxScanMeasurements> ixx{}, ixy{}, iyy{};  // its inverse
  std::array<std::uint8_t, kMaxScanMeasurements> used{};

  Vec2 pos(std::size_t j) const { return {x[j], y[j]}; }
  Mat2 cov(std::size_t j) const {
    Mat2 c;
    c << cxx[j], cxy[j], cxy[j], cyy[j];
    return c;
  }
  // Stores position and covariance (and its inverse). False if the covariance is not PD.
  bool set(std::size_t j, const Vec2& p, const Mat2& c);
  void mark_used(std::size_t j) {
    if (!used[j]) {
      used[j] = 1;
      --n_free;
    }
  }
};

class MeasurementWindow {
 public:
  explicit MeasurementWindow(std::size_t capacity_scans = kMaxWindowScans);

  // Starts a new (empty) scan at t_ns as age 0; drops the oldest if the window is full.
  // Returns true if a scan was evicted.
  bool push_scan(std::int64_t t_ns);
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  // age 0 = newest. Precondition age < size().
  WindowScan& scan(std::size_t age) { return scans_[index(age)]; }
  const WindowScan& scan(std::size_t age) const { return scans_[index(age)]; }

  // Moves every free (unused) stored measurement to the next frame. Returns how many were lost
  // (behind the camera or non-finite after the transform; they are flagged used).
  std::size_t transform(const Eigen::Matrix3d& H);
  // Coasting without a homography: adds var to every free measurement's position variance.
  void inflate(double var);
  void clear() { size_ = 0; head_ = 0; }
  // Empties the window and sets its capacity (clamped to [1, kMaxWindowScans]) in place: no
  // temporary window (a MeasurementWindow is ~65 KB; a temporary would blow the stack budget).
  void reset(std::size_t capacity_scans);

 private:
  std::size_t index(std::size_t age) const { return (head_ + capacity_ - age) % capacity_; }
  std::array<WindowScan, kMaxWindowScans> scans_{};
  std::size_t capacity_;
  std::size_t head_ = 0;  // newest
  std::size_t size_ = 0;
};

}  // namespace kestrel::algo::mtt
