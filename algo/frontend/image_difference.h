// Homography-compensated image differencing: the paper's "image difference method" (Section
// "Visual Front End": warp one image into the frame of the other with the homography, find
// blobs of disparity caused by moving objects, take their centres as measurements).
// One fused pass per frame, no intermediate images: for every pixel x of frame k the previous
// frame is sampled bilinearly at H_px^-1 x (the inverse-mapped warp cv::warpPerspective would
// compute), |I_k - warped I_{k-1}| is thresholded and counted per block of block x block pixels.
// A block is "on" when at least block_min_pixels pixels differ (a counting opening that removes
// isolated noise pixels); a 3x3 dilation of the block grid closes gaps (morphological closing);
// 8-connected components are found by union-find on the block grid; components of at least
// min_blob_blocks blocks become measurements (centroid weighted by the difference counts,
// unprojected to normalized coordinates; box; covariance from the spread). Pixels whose
// pre-image falls outside frame k-1 never count. Velocity is not observed by this source (0).
// Why fused and in-house: cv::warpPerspective allocates on every call (parallel_for_ jobs,
// ~1200 allocations per 640x480 frame measured with the allocation guard) and absdiff once;
// this loop is allocation-free and touches each pixel once.
// Capacity: grid buffers sized at init; at most kMaxBlobs components are considered, the
// kMaxMeasurements heaviest kept. The ghost at the target's previous position merges with the
// current blob when they overlap, which biases the centre by up to half the frame motion.
#pragma once
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "algo/types/types.h"

namespace kestrel::algo {

constexpr int kMaxBlobs = 1024;

struct DifferenceParams {
  int threshold = 28;          // grey levels: |I_k - warped I_{k-1}| above this counts
  int block = 4;               // block side, pixels
  int block_min_pixels = 6;    // differing pixels for a block to be on (of block^2)
  bool dilate = true;          // 3x3 closing on the block grid
  int min_blob_blocks = 4;     // smallest component (blocks, after dilation)
  int max_blob_blocks = 4000;  // larger components are rejected (e.g. a failed homography)
  int border_px = 4;           // image border that never counts
};

class ImageDifferencer {
 public:
  // kInvalid for sizes/params out of range. The only call that allocates.
  bool init(int width, int height, const DifferenceParams& p);
  // prev: frame k-1 (8-bit, any stride), cur: frame k, H_px: cur ~ H_px prev in pixels.
  // Appends up to kMaxMeasurements blobs to scan (cleared first). Returns the blob count
  // before the capacity cut, or -1 if H_px is not invertible/finite.
  int run(const std::uint8_t* prev, int prev_stride, const cv::Mat& cur, const Eigen::Matrix3d& H_px,
          const CameraModel& cam, MeasurementScan& scan);
  // Block grid after the last run: 0 off, 1 on (after dilation); grid_w() x grid_h().
  const std::uint8_t* on_grid() const { return on_.data(); }
  int grid_w() const { return gw_; }
  int grid_h() const { return gh_; }

 private:
  int find(int i);
  DifferenceParams p_{};
  int w_ = 0, h_ = 0, gw_ = 0, gh_ = 0;
  std::vector<std::uint16_t> count_;
  std::vector<std::uint8_t> invalid_, raw_, on_;
  std::vector<std::int32_t> parent_;
  std::vector<float> acc_;  // per root: w, wx, wy, wxx, wyy, wxy, x0, y0, x1, y1, area
  std::vector<std::int32_t> roots_;
};

}  // namespace kestrel::algo
