#include "algo/target/target_model.h"

#include <algorithm>
#include <cmath>

namespace kestrel::algo::target {

bool TargetModel::init(const TargetModelParams& p) {
  init_ = false;
  active_ = false;
  if (!(p.template_px >= 4 && p.template_px <= kTemplateMaxPx && p.min_template_px >= 2 &&
        p.min_template_px <= p.template_px && p.max_upsample >= 1.0f && std::isfinite(p.max_upsample) &&
        p.scale_step > 1.0f && p.scale_step < 1.5f && p.scales >= 1 && p.scales <= kMaxScales && (p.scales % 2) == 1 &&
        p.scale_penalty >= 0.0f && p.scale_penalty < 1.0f && p.scale_gain > 0.0f && p.scale_gain <= 1.0f && p.learn_rate >= 0.0f && p.learn_rate <= 1.0f &&
        p.learn_min_score >= -1.0f && p.learn_min_score <= 1.0f && p.distance_penalty >= 0.0f && p.distance_penalty < 1.0f))
    return false;
  p_ = p;
  init_ = true;
  return true;
}

void TargetModel::sample(const cv::Mat& img, float cx, float cy, float step, int w, int h, float* out) {
  const int W = img.cols, H = img.rows, nc = img.channels();
  const float x0 = cx - 0.5f * static_cast<float>(w - 1) * step, y0 = cy - 0.5f * static_cast<float>(h - 1) * step;
  // Above 1.5 frame pixels per model pixel: 4 bilinear taps a quarter step apart (anti-alias).
  const bool multi = step > 1.5f;
  const float q = multi ? 0.25f * step : 0.0f;
  auto at = [&](float x, float y, int c) {
    x = std::clamp(x, 0.0f, static_cast<float>(W - 1));
    y = std::clamp(y, 0.0f, static_cast<float>(H - 1));
    const int xi = std::min(static_cast<int>(x), W - 2 < 0 ? 0 : W - 2), yi = std::min(static_cast<int>(y), H - 2 < 0 ? 0 : H - 2);
    const float fx = x - static_cast<float>(xi), fy = y - static_cast<float>(yi);
    const std::uint8_t* r0 = img.ptr<std::uint8_t>(yi);
    const std::uint8_t* r1 = img.ptr<std::uint8_t>(std::min(yi + 1, H - 1));
    const int i0 = xi * nc + c, i1 = std::min(xi + 1, W - 1) * nc + c;
    const float a = r0[i0] + fx * (static_cast<float>(r0[i1]) - r0[i0]);
    const float b = r1[i0] + fx * (static_cast<float>(r1[i1]) - r1[i0]);
    return a + fy * (b - a);
  };
  for (int c = 0; c < nc; ++c) {
    float* o = out + c * w * h;
    for (int j = 0; j < h; ++j) {
      const float y = y0 + static_cast<float>(j) * step;
      for (int i = 0; i < w; ++i) {
        const float x = x0 + static_cast<float>(i) * step;
        o[j * w + i] = multi ? 0.25f * (at(x - q, y - q, c) + at(x + q, y - q, c) + at(x - q, y + q, c) + at(x + q, y + q, c))
                             : at(x, y, c);
      }
    }
  }
}

bool TargetModel::normalise(const float* src, int n, int nc, float* dst, float& norm) {
  double s2 = 0;
  for (int c = 0; c < nc; ++c) {
    const float* a = src + c * n;
    float* d = dst + c * n;
    double s = 0;
    for (int i = 0; i < n; ++i) s += a[i];
    const float mean = static_cast<float>(s / n);
    for (int i = 0; i < n; ++i) {
      d[i] = a[i] - mean;
      s2 += static_cast<double>(d[i]) * d[i];
    }
  }
  norm = static_cast<float>(std::sqrt(s2));
  return norm > 1e-3f * static_cast<float>(n * nc);  // not flat
}

bool TargetModel::start(const cv::Mat& img, const PxRect& box) {
  active_ = false;
  if (!init_ || img.empty() || (img.type() != CV_8UC1 && img.type() != CV_8UC3) || img.cols < 2 || img.rows < 2) return false;
  type_ = img.type();
  nc_ = img.channels();
  if (!(std::isfinite(box.cx) && std::isfinite(box.cy) && box.w >= 2.0f && box.h >= 2.0f && std::isfinite(box.w) &&
        std::isfinite(box.h)))
    return false;
  const float f = std::min(static_cast<float>(p_.template_px) / std::max(box.w, box.h), p_.max_upsample);
  bw_ = box.w * f;
  bh_ = box.h * f;
  tw_ = std::clamp(static_cast<int>(std::lround(bw_)), p_.min_template_px, kTemplateMaxPx);
  th_ = std::clamp(static_cast<int>(std::lround(bh_)), p_.min_template_px, kTemplateMaxPx);
  sample(img, box.cx, box.cy, 1.0f / f, tw_, th_, tmpl_.data());
  if (!normalise(tmpl_.data(), tw_ * th_, nc_, tmpl_zm_.data(), tnorm_)) return false;
  init_zm_ = tmpl_zm_;
  init_norm_ = tnorm_;
  active_ = true;
  return true;
}

float TargetModel::correlate(const float* tmpl, float tnorm, int sw, int sh, int r, float& dx, float& dy, float& raw) {
  // Integral images of the patch and of its square, per channel.
  const int iw = sw + 1;
  for (int c = 0; c < nc_; ++c) {
    Integral& si = sum_[static_cast<std::size_t>(c)];
    Integral& si2 = sum2_[static_cast<std::size_t>(c)];
    const float* plane = search_.data() + c * sw * sh;
    for (int i = 0; i < iw; ++i) si[static_cast<std::size_t>(i)] = si2[static_cast<std::size_t>(i)] = 0.0;
    for (int y = 0; y < sh; ++y) {
      double row = 0, row2 = 0;
      si[static_cast<std::size_t>((y + 1) * iw)] = si2[static_cast<std::size_t>((y + 1) * iw)] = 0.0;
      for (int x = 0; x < sw; ++x) {
        const double v = plane[y * sw + x];
        row += v;
        row2 += v * v;
        si[static_cast<std::size_t>((y + 1) * iw + x + 1)] = si[static_cast<std::size_t>(y * iw + x + 1)] + row;
        si2[static_cast<std::size_t>((y + 1) * iw + x + 1)] = si2[static_cast<std::size_t>(y * iw + x + 1)] + row2;
      }
    }
  }
  const int n = tw_ * th_, side = 2 * r + 1;
  auto box_sum = [&](const Integral& s, int u, int v) {
    return s[static_cast<std::size_t>((v + th_) * iw + u + tw_)] - s[static_cast<std::size_t>(v * iw + u + tw_)] -
           s[static_cast<std::size_t>((v + th_) * iw + u)] + s[static_cast<std::size_t>(v * iw + u)];
  };
  const auto ncc_at = [&](int u, int v) {
    float dot = 0;
    double var = 0;
    for (int c = 0; c < nc_; ++c) {
      const float* tc = tmpl + c * n;
      const float* pc = search_.data() + c * sw * sh;
      for (int y = 0; y < th_; ++y) {
        const float* a = tc + y * tw_;
        const float* b = pc + (v + y) * sw + u;
        for (int x = 0; x < tw_; ++x) dot += a[x] * b[x];
      }
      const double s = box_sum(sum_[static_cast<std::size_t>(c)], u, v), s2 = box_sum(sum2_[static_cast<std::size_t>(c)], u, v);
      var += s2 - s * s / n;
    }
    return var > 1e-6 * n * nc_ ? static_cast<float>(dot / (static_cast<double>(tnorm) * std::sqrt(var))) : 0.0f;
  };
  const float rr = static_cast<float>(std::max(r, 1));
  const auto penalised = [&](int u, int v, float c) {
    const float du = static_cast<float>(u - r) / rr, dv = static_cast<float>(v - r) / rr;
    return c - p_.distance_penalty * (du * du + dv * dv);
  };
  // Every position within a radius of 8, else every second one, then the best one's neighbours.
  const int stride = r > 8 ? 2 : 1;
  float best = -1e9f;
  int bu = r, bv = r;
  const auto visit = [&](int u, int v) {
    const float c = ncc_at(u, v);
    ncc_[static_cast<std::size_t>(v * side + u)] = c;
    const float sc = penalised(u, v, c);
    if (sc > best) {
      best = sc;
      bu = u;
      bv = v;
    }
  };
  for (int v = 0; v < side; v += stride)
    for (int u = 0; u < side; u += stride) visit(u, v);
  if (stride > 1) {
    const int cu = bu, cv = bv;
    for (int v = std::max(cv - 1, 0); v <= std::min(cv + 1, side - 1); ++v)
      for (int u = std::max(cu - 1, 0); u <= std::min(cu + 1, side - 1); ++u)
        if ((u % stride) != 0 || (v % stride) != 0) visit(u, v);
  }
  raw = ncc_[static_cast<std::size_t>(bv * side + bu)];
  // Sub-pixel: a parabola through the best score and its neighbours on each axis.
  auto refine = [](float l, float c, float rgt) {
    const float d = l - 2.0f * c + rgt;
    return d < -1e-6f ? std::clamp(0.5f * (l - rgt) / d, -0.5f, 0.5f) : 0.0f;
  };
  dx = static_cast<float>(bu - r);
  dy = static_cast<float>(bv - r);
  if (bu > 0 && bu < side - 1) dx += refine(ncc_at(bu - 1, bv), raw, ncc_at(bu + 1, bv));
  if (bv > 0 && bv < side - 1) dy += refine(ncc_at(bu, bv - 1), raw, ncc_at(bu, bv + 1));
  return best;
}

ModelMatch TargetModel::search(const cv::Mat& img, const PxRect& pred, float radius_px, bool wide) {
  ModelMatch m;
  if (!active_ || !matches_type(img) || !(pred.h > 0.0f) || !std::isfinite(pred.h) ||
      !std::isfinite(pred.cx) || !std::isfinite(pred.cy) || !(radius_px >= 0.0f) || !std::isfinite(radius_px))
    return m;
  const float step0 = pred.h / bh_;
  float best_crit = -1e9f;
  // Scales: 1, then alternately up and down; wide: from about 0.64 to 1.56.
  const int ns = wide ? kMaxScales : p_.scales;
  const float ws = wide ? 1.25f : p_.scale_step;
  for (int k = 0; k < ns; ++k) {
    const int e = (k + 1) / 2 * ((k % 2) == 1 ? 1 : -1);
    const float s = std::pow(ws, static_cast<float>(e));
    const float step = step0 * s;
    if (!(step > 1e-3f)) continue;
    const int r = std::clamp(static_cast<int>(std::ceil(radius_px / step)), 1, kSearchMaxRadius);
    const int sw = tw_ + 2 * r, sh = th_ + 2 * r;
    sample(img, pred.cx, pred.cy, step, sw, sh, search_.data());
    float dx = 0, dy = 0, raw = 0;
    float sc = correlate(tmpl_zm_.data(), tnorm_, sw, sh, r, dx, dy, raw);
    if (wide) {
      float dx2 = 0, dy2 = 0, raw2 = 0;
      const float sc2 = correlate(init_zm_.data(), init_norm_, sw, sh, r, dx2, dy2, raw2);
      if (sc2 > sc) {
        sc = sc2;
        dx = dx2;
        dy = dy2;
        raw = raw2;
      }
    }
    if (e != 0) sc -= p_.scale_penalty * static_cast<float>(std::abs(e));
    const float g = step0 * (1.0f + p_.scale_gain * (s - 1.0f));
    const PxRect box{pred.cx + dx * step, pred.cy + dy * step, bw_ * g, bh_ * g};
    // The scale is chosen with the stored first template too: a blended template is smoother
    // and alone it prefers a larger, blurrier view of the target (the box would creep up).
    const float crit = 0.5f * (sc + stored_score(img, box));
    if (!m.found || crit > best_crit) {
      best_crit = crit;
      m.found = true;
      m.score = sc;
      m.raw = raw;
      m.scale = s;
      m.box = box;
    }
  }
  return m;
}

float TargetModel::stored_score(const cv::Mat& img, const PxRect& box) {
  if (!active_ || !matches_type(img) || !(box.h > 0.0f) || !std::isfinite(box.h)) return -1.0f;
  const int n = tw_ * th_ * nc_;
  sample(img, box.cx, box.cy, box.h / bh_, tw_, th_, patch_.data());
  float norm = 0;
  if (!normalise(patch_.data(), tw_ * th_, nc_, search_.data(), norm)) return 0.0f;
  double dot = 0;
  for (int i = 0; i < n; ++i) dot += static_cast<double>(search_[static_cast<std::size_t>(i)]) * init_zm_[static_cast<std::size_t>(i)];
  return static_cast<float>(dot / (static_cast<double>(norm) * init_norm_));
}

void TargetModel::learn(const cv::Mat& img, const PxRect& box, float score) {
  if (!active_ || !matches_type(img) || !(score >= p_.learn_min_score) || !(p_.learn_rate > 0.0f) || !(box.h > 0.0f)) return;
  const int n = tw_ * th_ * nc_;
  sample(img, box.cx, box.cy, box.h / bh_, tw_, th_, patch_.data());
  for (int i = 0; i < n; ++i) tmpl_[static_cast<std::size_t>(i)] += p_.learn_rate * (patch_[static_cast<std::size_t>(i)] - tmpl_[static_cast<std::size_t>(i)]);
  float norm = 0;
  if (normalise(tmpl_.data(), tw_ * th_, nc_, patch_.data(), norm)) {
    tmpl_zm_ = patch_;
    tnorm_ = norm;
  }
}

}  // namespace kestrel::algo::target
