// Appearance profile for track re-identification (paper "Track Selection": target
// recognition against a visual profile built online after the target was chosen). A track's
// box (normalized image coordinates, mapped to pixels with the pinhole fx, fy, cx, cy of the
// frame) is cut from a caller-provided cv::Mat view of the current frame, area-resampled
// into a fixed kPatchPx x kPatchPx patch (own bounded-cost resampler: cv::resize allocates a
// temporary per call) and, for colour frames, converted to HSV with imgproc (cv::cvtColor,
// allocation-free into the preallocated patch). The descriptor is a kernel-weighted histogram
// (Epanechnikov weights, so the box's centre counts more than the background in its corners):
// colour (CV_8UC3, BGR): kHueBins x kSatBins hue/saturation bins for saturated, bright pixels
// plus kGreyBins value bins for grey ones; grey (CV_8UC1): kGreyLevelBins grey-level bins.
// Histograms are compared with the Bhattacharyya coefficient sum sqrt(p q) in [0, 1].
// Capacity: all buffers are allocated in init(); extract() allocates nothing (asserted by
// tests/select with the allocation guard) and its cost does not depend on the box size.
#pragma once
#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

#include "algo/types/types.h"

namespace kestrel::algo {

constexpr int kPatchPx = 24;
constexpr int kHueBins = 16;
constexpr int kSatBins = 4;
constexpr int kGreyBins = 8;        // value bins for unsaturated pixels (colour frames)
constexpr int kGreyLevelBins = 32;  // grey-level bins (grey frames)
constexpr int kHistBins = kHueBins * kSatBins + kGreyBins;
static_assert(kGreyLevelBins <= kHistBins);

enum class AppearanceStatus : std::uint8_t {
  kOk = 0,
  kNotInitialized,
  kInvalidArgument,  // empty frame, unsupported type, non-finite box
  kOutOfFrame,       // box (after clipping) smaller than 2 x 2 pixels
  kEmpty,            // no weight in the histogram
};

enum class HistKind : std::uint8_t { kNone = 0, kHueSat, kGrey };

struct Histogram {
  std::array<float, kHistBins> bin{};
  HistKind kind = HistKind::kNone;  // kNone: not valid
  bool valid() const { return kind != HistKind::kNone; }
};

struct AppearanceParams {
  // Pinhole mapping normalized -> pixel (u = fx x + cx) of the frames given to extract().
  float fx = 500.0f, fy = 500.0f, cx = 320.0f, cy = 240.0f;
  int min_box_px = 8;        // boxes are grown around their centre to at least this
  float box_scale = 1.0f;    // boxes are scaled about their centre by this
  int sat_min = 50;          // HSV S below this (0..255): a grey pixel
  int val_min = 40;          // HSV V below this: a grey (dark) pixel
};

class AppearanceExtractor {
 public:
  AppearanceStatus init(const AppearanceParams& p);  // allocates the patch buffers
  const AppearanceParams& params() const { return p_; }
  void set_camera(float fx, float fy, float cx, float cy);
  // Descriptor of the box in the frame (CV_8UC3 BGR or CV_8UC1).
  AppearanceStatus extract(const cv::Mat& frame, const Box& box, Histogram& out);
  // Pixel rectangle the box maps to (clipped); false if degenerate.
  bool pixel_rect(const cv::Mat& frame, const Box& box, cv::Rect& r) const;

 private:
  AppearanceParams p_;
  bool init_ = false;
  cv::Mat patch3_, patch1_, hsv_;
  std::array<float, kPatchPx * kPatchPx> w_{};
};

// Bhattacharyya coefficient of two normalized histograms of the same kind (0 otherwise).
float hist_similarity(const Histogram& a, const Histogram& b);
// profile <- (1 - alpha) profile + alpha h (renormalized); h must be valid and of the same kind.
void hist_blend(Histogram& profile, const Histogram& h, float alpha);

}  // namespace kestrel::algo
