// Appearance model of the one designated target: a template of the target's box, in colour
// when the frame is BGR (a target and ground of the same grey level still differ in colour),
// matched by normalized cross-correlation (zero-mean, own implementation: imgproc's
// matchTemplate allocates temporaries per call) in a small search window, at a few scales
// around the current one (the box follows the target's scale change), and blended slowly into
// the template while it matches well. The initial template is kept as the stored model that a
// re-acquisition is also matched against (a blended template can drift over an occluder).
// Everything is in pixels of the frame given to search(); the frame is resampled into the
// model's own scale (the template's longer side is template_px), so the cost per search does
// not depend on the target's size: (2 r + 1)^2 positions of a template of at most
// kTemplateMaxPx x kTemplateMaxPx, per scale. Capacity: the buffers are fixed arrays inside
// the object; nothing allocates after construction (asserted by tests/target).
#pragma once
#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

namespace kestrel::algo::target {

constexpr int kTemplateMaxPx = 24;  // longer template side at the model's scale
constexpr int kSearchMaxRadius = 24;  // search radius cap, template pixels
constexpr int kSearchMaxPx = kTemplateMaxPx + 2 * kSearchMaxRadius;
constexpr int kMaxScales = 5;
constexpr int kMaxChannels = 3;  // a BGR frame is matched in colour, a grey one in grey

// A box in pixels: centre and size.
struct PxRect {
  float cx = 0, cy = 0, w = 0, h = 0;
};

struct TargetModelParams {
  int template_px = 24;         // longer template side (<= kTemplateMaxPx)
  int min_template_px = 6;      // shorter side at least this (a thin target is resampled wider)
  float max_upsample = 2.0f;    // template pixels per frame pixel at most (small targets)
  float scale_step = 1.05f;     // scales tried: 1 and scale_step^(+-1) ...
  int scales = 3;               // ... this many in all (odd, <= kMaxScales)
  float scale_penalty = 0.01f;  // score handicap of a scale other than 1 (no drift on noise)
  float scale_gain = 1.0f;      // the box takes this fraction of the best scale's change per frame
  float learn_rate = 0.1f;      // template <- (1 - a) template + a patch, while it matches ...
  float learn_min_score = 0.55f;  // ... at least this well
  float distance_penalty = 0.3f;  // score handicap at the edge of the search radius (quadratic)
};

struct ModelMatch {
  bool found = false;   // a score was computed
  PxRect box;           // best box (the target's new position and size)
  float score = -1.0f;  // NCC in [-1, 1], after the penalties
  float raw = -1.0f;    // NCC without the penalties
  float scale = 1.0f;   // the box scale relative to the predicted one
};

class TargetModel {
 public:
  bool init(const TargetModelParams& p);  // false: bad parameters
  // Takes the template from the box of this frame (CV_8UC1 grey or CV_8UC3 colour: the model
  // then matches frames of that type only); false (inactive) if it is degenerate.
  bool start(const cv::Mat& img, const PxRect& box);
  void stop() { active_ = false; }
  bool active() const { return active_; }
  // Best match of the template in the window of `radius_px` frame pixels around pred's centre,
  // at pred's size times the scales (wide: the stored model too, and scales down to smaller).
  ModelMatch search(const cv::Mat& img, const PxRect& pred, float radius_px, bool wide = false);
  // NCC of the stored first template with the patch at `box` (no search).
  float stored_score(const cv::Mat& img, const PxRect& box);
  // Blends the patch at `box` into the template (only if score >= learn_min_score).
  void learn(const cv::Mat& img, const PxRect& box, float score);
  int template_w() const { return tw_; }
  int template_h() const { return th_; }
  const TargetModelParams& params() const { return p_; }

 private:
  // Samples the frame around (cx, cy) at `step` frame pixels per model pixel into out (w x h per
  // channel, channel planes one after the other).
  static void sample(const cv::Mat& img, float cx, float cy, float step, int w, int h, float* out);
  // Zero-mean (per channel: nc planes of n values) template and its norm (false: flat).
  static bool normalise(const float* src, int n, int nc, float* dst, float& norm);
  bool matches_type(const cv::Mat& img) const { return !img.empty() && img.type() == type_ && img.cols >= 2 && img.rows >= 2; }
  // Best zero-mean NCC of tmpl over the search patch; position relative to the patch centre.
  // Returns the penalised score (distance from the centre) and the raw NCC there.
  float correlate(const float* tmpl, float tnorm, int sw, int sh, int r, float& dx, float& dy, float& raw);

  TargetModelParams p_;
  bool init_ = false, active_ = false;
  int tw_ = 0, th_ = 0;  // template size
  int nc_ = 1, type_ = CV_8UC1;  // channels of the frames the template is matched in
  float bw_ = 0, bh_ = 0;  // the box in template pixels (the template may be wider than a thin box)
  std::array<float, kMaxChannels * kTemplateMaxPx * kTemplateMaxPx> tmpl_{}, tmpl_zm_{}, init_zm_{}, patch_{};
  float tnorm_ = 0, init_norm_ = 0;
  std::array<float, kMaxChannels * kSearchMaxPx * kSearchMaxPx> search_{};
  using Integral = std::array<double, (kSearchMaxPx + 1) * (kSearchMaxPx + 1)>;
  std::array<Integral, kMaxChannels> sum_{}, sum2_{};
  std::array<float, (2 * kSearchMaxRadius + 1) * (2 * kSearchMaxRadius + 1)> ncc_{};
};

}  // namespace kestrel::algo::target
