#include "algo/select/appearance.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace kestrel::algo {
namespace {

// Area resampling of roi into the kPatchPx x kPatchPx patch dst (same type, C channels):
// each patch cell averages up to kSub x kSub evenly spread pixels of its source cell, so the
// cost is bounded (<= 24*24*16 pixel reads) whatever the box size. cv::resize allocates a
// temporary buffer per call, which the loop may not do.
template <int C>
void resample_area(const cv::Mat& roi, cv::Mat& dst) {
  constexpr int kSub = 4;
  const int w = roi.cols, h = roi.rows;
  for (int py = 0; py < kPatchPx; ++py) {
    const int y0 = py * h / kPatchPx;
    const int y1 = std::max(y0 + 1, (py + 1) * h / kPatchPx);
    const int ny = std::min(kSub, y1 - y0);
    std::uint8_t* out = dst.ptr<std::uint8_t>(py);
    for (int px = 0; px < kPatchPx; ++px) {
      const int x0 = px * w / kPatchPx;
      const int x1 = std::max(x0 + 1, (px + 1) * w / kPatchPx);
      const int nx = std::min(kSub, x1 - x0);
      int acc[C] = {};
      for (int sy = 0; sy < ny; ++sy) {
        const int y = y0 + ((y1 - y0) * (2 * sy + 1)) / (2 * ny);
        const std::uint8_t* row = roi.ptr<std::uint8_t>(y);
        for (int sx = 0; sx < nx; ++sx) {
          const int x = x0 + ((x1 - x0) * (2 * sx + 1)) / (2 * nx);
          for (int c = 0; c < C; ++c) acc[c] += row[C * x + c];
        }
      }
      const int n = nx * ny;
      for (int c = 0; c < C; ++c) out[C * px + c] = static_cast<std::uint8_t>((acc[c] + n / 2) / n);
    }
  }
}

}  // namespace

AppearanceStatus AppearanceExtractor::init(const AppearanceParams& p) {
  if (!(p.fx > 0 && p.fy > 0 && std::isfinite(p.cx) && std::isfinite(p.cy) && p.min_box_px >= 2 &&
        p.box_scale > 0 && std::isfinite(p.box_scale)))
    return AppearanceStatus::kInvalidArgument;
  p_ = p;
  patch3_.create(kPatchPx, kPatchPx, CV_8UC3);
  patch1_.create(kPatchPx, kPatchPx, CV_8UC1);
  hsv_.create(kPatchPx, kPatchPx, CV_8UC3);
  const float c = 0.5f * static_cast<float>(kPatchPx - 1);
  for (int y = 0; y < kPatchPx; ++y)
    for (int x = 0; x < kPatchPx; ++x) {
      const float dx = (static_cast<float>(x) - c) / (c + 1.0f), dy = (static_cast<float>(y) - c) / (c + 1.0f);
      w_[static_cast<std::size_t>(y * kPatchPx + x)] = std::fmax(0.0f, 1.0f - (dx * dx + dy * dy));
    }
  // Warm-up: OpenCV allocates its colour-conversion tables and per-thread state on the first
  // call; do that here so extract() never allocates.
  patch3_.setTo(cv::Scalar(0, 0, 0));
  patch1_.setTo(cv::Scalar(0));
  cv::cvtColor(patch3_, hsv_, cv::COLOR_BGR2HSV);
  init_ = true;
  return AppearanceStatus::kOk;
}

void AppearanceExtractor::set_camera(float fx, float fy, float cx, float cy) {
  if (fx > 0 && fy > 0 && std::isfinite(cx) && std::isfinite(cy)) {
    p_.fx = fx;
    p_.fy = fy;
    p_.cx = cx;
    p_.cy = cy;
  }
}

bool AppearanceExtractor::pixel_rect(const cv::Mat& frame, const Box& box, cv::Rect& r) const {
  if (!(std::isfinite(box.x0) && std::isfinite(box.x1) && std::isfinite(box.y0) && std::isfinite(box.y1)))
    return false;
  const float uc = p_.fx * 0.5f * (box.x0 + box.x1) + p_.cx, vc = p_.fy * 0.5f * (box.y0 + box.y1) + p_.cy;
  const float mn = static_cast<float>(p_.min_box_px);
  const float w = std::fmax(mn, p_.box_scale * p_.fx * std::fabs(box.x1 - box.x0));
  const float h = std::fmax(mn, p_.box_scale * p_.fy * std::fabs(box.y1 - box.y0));
  const float lim = 1e6f;
  if (!(std::fabs(uc) < lim && std::fabs(vc) < lim && w < lim && h < lim)) return false;
  const int u0 = std::max(0, static_cast<int>(std::floor(uc - 0.5f * w)));
  const int v0 = std::max(0, static_cast<int>(std::floor(vc - 0.5f * h)));
  const int u1 = std::min(frame.cols, static_cast<int>(std::ceil(uc + 0.5f * w)));
  const int v1 = std::min(frame.rows, static_cast<int>(std::ceil(vc + 0.5f * h)));
  if (u1 - u0 < 2 || v1 - v0 < 2) return false;
  r = cv::Rect(u0, v0, u1 - u0, v1 - v0);
  return true;
}

AppearanceStatus AppearanceExtractor::extract(const cv::Mat& frame, const Box& box, Histogram& out) {
  out.kind = HistKind::kNone;
  if (!init_) return AppearanceStatus::kNotInitialized;
  if (frame.empty() || frame.dims != 2 || (frame.type() != CV_8UC3 && frame.type() != CV_8UC1))
    return AppearanceStatus::kInvalidArgument;
  if (!(std::isfinite(box.x0) && std::isfinite(box.x1) && std::isfinite(box.y0) && std::isfinite(box.y1)))
    return AppearanceStatus::kInvalidArgument;
  cv::Rect r;
  if (!pixel_rect(frame, box, r)) return AppearanceStatus::kOutOfFrame;
  const cv::Mat roi = frame(r);
  out.bin.fill(0.0f);
  float total = 0.0f;
  if (frame.type() == CV_8UC3) {
    resample_area<3>(roi, patch3_);
    cv::cvtColor(patch3_, hsv_, cv::COLOR_BGR2HSV);
    for (int y = 0; y < kPatchPx; ++y) {
      const std::uint8_t* px = hsv_.ptr<std::uint8_t>(y);
      for (int x = 0; x < kPatchPx; ++x) {
        const float w = w_[static_cast<std::size_t>(y * kPatchPx + x)];
        if (w <= 0.0f) continue;
        const int hh = px[3 * x], s = px[3 * x + 1], v = px[3 * x + 2];
        int b;
        if (s >= p_.sat_min && v >= p_.val_min) {
          const int hb = std::min(kHueBins - 1, hh * kHueBins / 180);
          const int sb = std::min(kSatBins - 1, (s - p_.sat_min) * kSatBins / (256 - p_.sat_min));
          b = hb * kSatBins + sb;
        } else {
          b = kHueBins * kSatBins + std::min(kGreyBins - 1, v * kGreyBins / 256);
        }
        out.bin[static_cast<std::size_t>(b)] += w;
        total += w;
      }
    }
    out.kind = HistKind::kHueSat;
  } else {
    resample_area<1>(roi, patch1_);
    for (int y = 0; y < kPatchPx; ++y) {
      const std::uint8_t* px = patch1_.ptr<std::uint8_t>(y);
      for (int x = 0; x < kPatchPx; ++x) {
        const float w = w_[static_cast<std::size_t>(y * kPatchPx + x)];
        if (w <= 0.0f) continue;
        out.bin[static_cast<std::size_t>(std::min(kGreyLevelBins - 1, px[x] * kGreyLevelBins / 256))] += w;
        total += w;
      }
    }
    out.kind = HistKind::kGrey;
  }
  if (!(total > 0.0f)) {
    out.kind = HistKind::kNone;
    return AppearanceStatus::kEmpty;
  }
  const float inv = 1.0f / total;
  for (float& b : out.bin) b *= inv;
  return AppearanceStatus::kOk;
}

float hist_similarity(const Histogram& a, const Histogram& b) {
  if (!a.valid() || a.kind != b.kind) return 0.0f;
  float s = 0.0f;
  for (std::size_t i = 0; i < a.bin.size(); ++i) s += std::sqrt(a.bin[i] * b.bin[i]);
  return std::fmin(1.0f, std::fmax(0.0f, s));
}

void hist_blend(Histogram& profile, const Histogram& h, float alpha) {
  if (!h.valid()) return;
  if (!profile.valid() || profile.kind != h.kind) {
    profile = h;
    return;
  }
  alpha = std::fmin(1.0f, std::fmax(0.0f, alpha));
  float total = 0.0f;
  for (std::size_t i = 0; i < profile.bin.size(); ++i) {
    profile.bin[i] = (1.0f - alpha) * profile.bin[i] + alpha * h.bin[i];
    total += profile.bin[i];
  }
  if (total > 0.0f)
    for (float& b : profile.bin) b /= total;
}

}  // namespace kestrel::algo
