#include "algo/features/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <Eigen/LU>

namespace kestrel::algo {

const char* to_string(FeatureStatus s) {
  switch (s) {
    case FeatureStatus::kOk: return "ok";
    case FeatureStatus::kInvalidParams: return "invalid params";
    case FeatureStatus::kNotInitialized: return "not initialized";
    case FeatureStatus::kBadImage: return "bad image";
    case FeatureStatus::kBadPrior: return "bad prior";
  }
  return "?";
}

namespace {

constexpr int kMaxTemplate = kMaxLkWindow + 2;

// Bilinear weights for a window whose top-left sample is at (x, y); returns the integer
// corner and fills the four weights. The same weights hold for every pixel of the window.
struct Bilinear {
  int ix, iy;
  float w00, w01, w10, w11;
};
inline Bilinear bilinear_at(float x, float y) {
  Bilinear b;
  const float fx = std::floor(x), fy = std::floor(y);
  b.ix = static_cast<int>(fx);
  b.iy = static_cast<int>(fy);
  const float a = x - fx, c = y - fy;
  b.w00 = (1.f - a) * (1.f - c);
  b.w01 = a * (1.f - c);
  b.w10 = (1.f - a) * c;
  b.w11 = a * c;
  return b;
}

// True if an n x n bilinear window with top-left integer corner (ix, iy) stays inside the
// addressable (padded) area of the level.
inline bool window_inside(const FeatureTracker::Level& L, int pad, int ix, int iy, int n) {
  return ix >= -pad && iy >= -pad && ix + n + 1 <= L.w + pad && iy + n + 1 <= L.h + pad;
}

inline void sample_window(const FeatureTracker::Level& L, const Bilinear& b, int n, float* out) {
  for (int j = 0; j < n; ++j) {
    const std::uint8_t* r0 = L.data + static_cast<std::ptrdiff_t>(b.iy + j) * L.stride + b.ix;
    const std::uint8_t* r1 = r0 + L.stride;
    float* o = out + j * n;
#pragma omp simd
    for (int i = 0; i < n; ++i) o[i] = b.w00 * r0[i] + b.w01 * r0[i + 1] + b.w10 * r1[i] + b.w11 * r1[i + 1];
  }
}

inline bool finite2(const Eigen::Vector2f& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

}  // namespace

FeatureStatus FeatureTracker::init(const FeatureTrackerParams& p) {
  initialized_ = false;
  const bool ok = p.width >= 32 && p.height >= 32 && p.width <= 8192 && p.height <= 8192 && p.target_features >= 1 &&
                  p.target_features <= static_cast<int>(kMaxFeatures) && p.grid_cols >= 1 && p.grid_rows >= 1 &&
                  p.grid_cols * p.grid_rows <= kMaxGridCells && p.lk_window >= 5 && p.lk_window <= kMaxLkWindow &&
                  (p.lk_window % 2) == 1 && p.pyramid_levels >= 1 && p.pyramid_levels <= kMaxPyramidLevels &&
                  p.lk_max_iterations >= 1 && p.lk_max_iterations <= 100 && std::isfinite(p.lk_epsilon_px) &&
                  p.lk_epsilon_px > 0 && std::isfinite(p.lk_min_eigen) && p.lk_min_eigen >= 0 &&
                  std::isfinite(p.lk_max_residual) && p.lk_max_residual > 0 && std::isfinite(p.fb_threshold_px) &&
                  p.fb_threshold_px > 0 && std::isfinite(p.min_eigen) && p.min_eigen > 0 &&
                  std::isfinite(p.min_distance_px) && p.min_distance_px >= 0 && p.border_px >= 2 &&
                  2 * p.border_px < std::min(p.width, p.height) && p.cell_sleep_frames >= 0 &&
                  p.cell_sleep_frames <= 250 && p.boost_factor >= 1 && p.boost_factor <= 64 &&
                  std::isfinite(p.boost_min_distance_px) && p.boost_min_distance_px >= 0 && p.boost_extra_features >= 0 &&
                  p.boost_frames >= 0 && p.boost_frames <= 250;
  if (!ok) return FeatureStatus::kInvalidParams;
  // The coarsest level must still hold a window.
  if (((p.width >> (p.pyramid_levels - 1)) < p.lk_window) || ((p.height >> (p.pyramid_levels - 1)) < p.lk_window))
    return FeatureStatus::kInvalidParams;
  p_ = p;
  pad_ = p.lk_window / 2 + 4;
  for (int k = 0; k < 2; ++k) {
    std::size_t total = 0;
    int w = p.width, h = p.height;
    std::size_t offs[kMaxPyramidLevels];
    for (int l = 0; l < p.pyramid_levels; ++l) {
      const int stride = (w + 2 * pad_ + 15) & ~15;
      offs[l] = total;
      total += static_cast<std::size_t>(stride) * (h + 2 * pad_) + 16;
      pyr_[k][l].w = w;
      pyr_[k][l].h = h;
      pyr_[k][l].stride = stride;
      w = (w + 1) / 2;
      h = (h + 1) / 2;
    }
    pyr_storage_[k].assign(total, 0);
    for (int l = 0; l < p.pyramid_levels; ++l)
      pyr_[k][l].data = pyr_storage_[k].data() + offs[l] + static_cast<std::size_t>(pad_) * pyr_[k][l].stride + pad_;
  }
  cell_w_ = (p.width + p.grid_cols - 1) / p.grid_cols;
  cell_h_ = (p.height + p.grid_rows - 1) / p.grid_rows;
  const int cells = p.grid_cols * p.grid_rows;
  cell_cap_ = (p.target_features + cells - 1) / cells;
  // Detection scratch: 3 gradient-product planes of (cell+2)^2 and one response plane;
  // the pyramid row buffer reuses it (needs width + 2 entries).
  const std::size_t plane = static_cast<std::size_t>(cell_w_ + 2) * (cell_h_ + 2);
  scratch_.assign(std::max(4 * plane, static_cast<std::size_t>(p.width + 2 * pad_ + 4)), 0.f);
  cand_.assign(static_cast<std::size_t>(cell_w_) * cell_h_, Candidate{0, 0, 0});
  cell_sleep_.fill(0);
  cell_boost_.fill(0);
  n_ = 0;
  have_prev_ = false;
  cur_ = 0;
  rotate_ = 0;
  stats_ = {};
  initialized_ = true;
  return FeatureStatus::kOk;
}

void FeatureTracker::reset() {
  n_ = 0;
  have_prev_ = false;
  cell_sleep_.fill(0);
  cell_boost_.fill(0);
}

void FeatureTracker::request_density(const Eigen::Vector2f& px, float radius_px) {
  if (!initialized_ || !finite2(px) || !(radius_px >= 0.f) || p_.boost_frames <= 0) return;
  const float r = std::min(radius_px, static_cast<float>(std::max(p_.width, p_.height)));
  const int cx0 = std::clamp(static_cast<int>((px.x() - r) / static_cast<float>(cell_w_)), 0, p_.grid_cols - 1);
  const int cx1 = std::clamp(static_cast<int>((px.x() + r) / static_cast<float>(cell_w_)), 0, p_.grid_cols - 1);
  const int cy0 = std::clamp(static_cast<int>((px.y() - r) / static_cast<float>(cell_h_)), 0, p_.grid_rows - 1);
  const int cy1 = std::clamp(static_cast<int>((px.y() + r) / static_cast<float>(cell_h_)), 0, p_.grid_rows - 1);
  for (int y = cy0; y <= cy1; ++y)
    for (int x = cx0; x <= cx1; ++x) {
      cell_boost_[static_cast<std::size_t>(y * p_.grid_cols + x)] = static_cast<std::uint8_t>(std::min(p_.boost_frames, 255));
      cell_sleep_[static_cast<std::size_t>(y * p_.grid_cols + x)] = 0;
    }
}

int FeatureTracker::cell_of(const Eigen::Vector2f& px) const {
  const int cx = std::clamp(static_cast<int>(px.x() / static_cast<float>(cell_w_)), 0, p_.grid_cols - 1);
  const int cy = std::clamp(static_cast<int>(px.y() / static_cast<float>(cell_h_)), 0, p_.grid_rows - 1);
  return cy * p_.grid_cols + cx;
}

static void replicate_border(FeatureTracker::Level& L, int pad) {
  for (int y = 0; y < L.h; ++y) {
    std::uint8_t* r = L.data + static_cast<std::ptrdiff_t>(y) * L.stride;
    std::memset(r - pad, r[0], pad);
    std::memset(r + L.w, r[L.w - 1], pad);
  }
  const std::uint8_t* top = L.data - pad;
  const std::uint8_t* bot = L.data + static_cast<std::ptrdiff_t>(L.h - 1) * L.stride - pad;
  for (int y = 1; y <= pad; ++y) {
    std::memcpy(L.data - static_cast<std::ptrdiff_t>(y) * L.stride - pad, top, L.w + 2 * pad);
    std::memcpy(L.data + static_cast<std::ptrdiff_t>(L.h - 1 + y) * L.stride - pad, bot, L.w + 2 * pad);
  }
}

void FeatureTracker::build_pyramid(const cv::Mat& grey, int which) {
  Level* lv = pyr_[which];
  for (int y = 0; y < lv[0].h; ++y) std::memcpy(lv[0].data + static_cast<std::ptrdiff_t>(y) * lv[0].stride, grey.ptr(y), lv[0].w);
  replicate_border(lv[0], pad_);
  // [1 2 1] x [1 2 1] / 16, decimated by 2. Reads src columns/rows -1 .. 2w (inside the pad).
  float* row = scratch_.data();
  for (int l = 1; l < p_.pyramid_levels; ++l) {
    const Level& s = lv[l - 1];
    Level& d = lv[l];
    const int sw = 2 * d.w + 1;  // source columns -1 .. 2 d.w - 1
    for (int y = 0; y < d.h; ++y) {
      const std::uint8_t* r0 = s.data + static_cast<std::ptrdiff_t>(2 * y - 1) * s.stride - 1;
      const std::uint8_t* r1 = r0 + s.stride;
      const std::uint8_t* r2 = r1 + s.stride;
      for (int x = 0; x < sw; ++x) row[x] = static_cast<float>(r0[x] + 2 * r1[x] + r2[x]);
      std::uint8_t* o = d.data + static_cast<std::ptrdiff_t>(y) * d.stride;
      for (int x = 0; x < d.w; ++x) {
        const float v = (row[2 * x] + 2.f * row[2 * x + 1] + row[2 * x + 2]) * (1.f / 16.f);
        o[x] = static_cast<std::uint8_t>(v + 0.5f);
      }
    }
    replicate_border(d, pad_);
  }
}

bool FeatureTracker::track_point(int a, int b, const Eigen::Vector2f& p, Eigen::Vector2f& q, int levels) const {
  const int n = p_.lk_window, r = n / 2, m = n + 2;
  float tmpl[kMaxTemplate * kMaxTemplate];
  float T[kMaxLkWindow * kMaxLkWindow], Ix[kMaxLkWindow * kMaxLkWindow], Iy[kMaxLkWindow * kMaxLkWindow];
  float J[kMaxLkWindow * kMaxLkWindow];
  const int L = levels > 0 ? std::min(levels, p_.pyramid_levels) : p_.pyramid_levels;
  float scale = 1.f / static_cast<float>(1 << (L - 1));
  Eigen::Vector2f d = (q - p) * scale;
  const float eps2 = p_.lk_epsilon_px * p_.lk_epsilon_px;
  const float inv_n = 1.f / static_cast<float>(n * n);
  for (int l = L - 1; l >= 0; --l, scale *= 2.f) {
    const Level& I0 = pyr_[a][l];
    const Level& I1 = pyr_[b][l];
    const Eigen::Vector2f pl = p * scale;
    const Bilinear bt = bilinear_at(pl.x() - static_cast<float>(r + 1), pl.y() - static_cast<float>(r + 1));
    if (!window_inside(I0, pad_, bt.ix, bt.iy, m)) return false;
    sample_window(I0, bt, m, tmpl);
    float a11 = 0, a12 = 0, a22 = 0;
    for (int j = 0; j < n; ++j) {
      const float* t0 = tmpl + j * m;
      const float* t1 = t0 + m;
      const float* t2 = t1 + m;
#pragma omp simd reduction(+ : a11, a12, a22)
      for (int i = 0; i < n; ++i) {
        const float gx = (3.f * (t0[i + 2] - t0[i]) + 10.f * (t1[i + 2] - t1[i]) + 3.f * (t2[i + 2] - t2[i])) * (1.f / 32.f);
        const float gy = (3.f * (t2[i] - t0[i]) + 10.f * (t2[i + 1] - t0[i + 1]) + 3.f * (t2[i + 2] - t0[i + 2])) * (1.f / 32.f);
        const int k = j * n + i;
        Ix[k] = gx;
        Iy[k] = gy;
        T[k] = t1[i + 1];
        a11 += gx * gx;
        a12 += gx * gy;
        a22 += gy * gy;
      }
    }
    const float det = a11 * a22 - a12 * a12;
    const float min_eig = 0.5f * ((a11 + a22) - std::sqrt((a11 - a22) * (a11 - a22) + 4.f * a12 * a12)) * inv_n;
    if (!(min_eig >= p_.lk_min_eigen) || !(det > 1e-6f)) {
      if (l == 0) return false;
      d *= 2.f;
      continue;
    }
    const float inv_det = 1.f / det;
    Eigen::Vector2f ql = pl + d;
    Eigen::Vector2f prev_delta(0, 0);
    float mean_abs = 0;
    for (int it = 0; it < p_.lk_max_iterations; ++it) {
      const Bilinear bj = bilinear_at(ql.x() - static_cast<float>(r), ql.y() - static_cast<float>(r));
      if (!window_inside(I1, pad_, bj.ix, bj.iy, n)) return false;
      sample_window(I1, bj, n, J);
      float b1 = 0, b2 = 0, sabs = 0;
      const int nn = n * n;
#pragma omp simd reduction(+ : b1, b2, sabs)
      for (int k = 0; k < nn; ++k) {
        const float e = J[k] - T[k];
        b1 += Ix[k] * e;
        b2 += Iy[k] * e;
        sabs += std::abs(e);
      }
      mean_abs = sabs * inv_n;
      const Eigen::Vector2f delta(-(a22 * b1 - a12 * b2) * inv_det, -(a11 * b2 - a12 * b1) * inv_det);
      if (!finite2(delta)) return false;
      if (it > 0 && std::abs(delta.x() + prev_delta.x()) < 0.01f && std::abs(delta.y() + prev_delta.y()) < 0.01f) {
        ql += 0.5f * delta;
        break;
      }
      ql += delta;
      prev_delta = delta;
      // Coarse levels only seed the next one (whose basin is ~r px): 0.1 level px is plenty.
      if (delta.squaredNorm() < (l > 0 ? std::max(eps2, 0.01f) : eps2)) break;
    }
    d = ql - pl;
    if (l == 0 && !(mean_abs <= p_.lk_max_residual)) return false;
    if (l > 0) d *= 2.f;
  }
  q = p + d;
  return finite2(q);
}

bool FeatureTracker::far_from_features(float x, float y, float min_d2) const {
  const int cx = std::clamp(static_cast<int>(x) / cell_w_, 0, p_.grid_cols - 1);
  const int cy = std::clamp(static_cast<int>(y) / cell_h_, 0, p_.grid_rows - 1);
  const float md = std::sqrt(min_d2);
  const int rx = static_cast<int>(std::ceil(md / static_cast<float>(cell_w_)));
  const int ry = static_cast<int>(std::ceil(md / static_cast<float>(cell_h_)));
  for (int yy = std::max(0, cy - ry); yy <= std::min(p_.grid_rows - 1, cy + ry); ++yy) {
    for (int xx = std::max(0, cx - rx); xx <= std::min(p_.grid_cols - 1, cx + rx); ++xx) {
      for (int i = head_[yy * p_.grid_cols + xx]; i >= 0; i = next_[i]) {
        const float dx = feats_[i].cur_px.x() - x, dy = feats_[i].cur_px.y() - y;
        if (dx * dx + dy * dy < min_d2) return false;
      }
    }
  }
  return true;
}

void FeatureTracker::link_cells() {
  const int cells = p_.grid_cols * p_.grid_rows;
  std::fill(head_.begin(), head_.begin() + cells, static_cast<std::int16_t>(-1));
  std::fill(cell_count_.begin(), cell_count_.begin() + cells, static_cast<std::uint16_t>(0));
  for (std::size_t i = 0; i < n_; ++i) {
    const int c = cell_of(feats_[i].cur_px);
    next_[i] = head_[c];
    head_[c] = static_cast<std::int16_t>(i);
    ++cell_count_[c];
  }
}

void FeatureTracker::prune_excess() {
  // Over the target (boosted corners left behind): drop the youngest features of over-full,
  // non-boosted cells until the target holds again.
  const int cells = p_.grid_cols * p_.grid_rows;
  int excess = static_cast<int>(n_) - p_.target_features;
  if (excess <= 0) return;
  for (int c = 0; c < cells && excess > 0; ++c) {
    if (cell_boost_[c] > 0) continue;
    while (cell_count_[c] > cell_cap_ && excess > 0) {
      int youngest = -1;
      for (int i = head_[c]; i >= 0; i = next_[i])
        if (!drop_[i] && (youngest < 0 || feats_[i].age < feats_[youngest].age)) youngest = i;
      if (youngest < 0) break;
      drop_[youngest] = 1;
      ++stats_.pruned;
      --cell_count_[c];
      --excess;
    }
  }
  std::size_t w = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    if (drop_[i]) {
      drop_[i] = 0;
      continue;
    }
    feats_[w++] = feats_[i];
  }
  n_ = w;
  link_cells();
}

void FeatureTracker::replenish() {
  const int cells = p_.grid_cols * p_.grid_rows;
  link_cells();
  prune_excess();
  for (int c = 0; c < cells; ++c)
    if (cell_sleep_[c] > 0) --cell_sleep_[c];

  const Level& L0 = pyr_[cur_][0];
  const int target = p_.target_features;
  const int hard_cap = std::min(static_cast<int>(kMaxFeatures), target + p_.boost_extra_features);
  const float thr = p_.min_eigen;
  // Recovery (e.g. after a blank frame): below half the target, sleeping cells are searched too.
  const bool recovery = 2 * static_cast<int>(n_) < target;
  for (int step = 0; step < cells && static_cast<int>(n_) < hard_cap; ++step) {
    const int c = (rotate_ + step) % cells;
    const bool boosted = cell_boost_[c] > 0;
    if (cell_sleep_[c] > 0 && !recovery && !boosted) continue;
    const int cap = boosted ? cell_cap_ * p_.boost_factor : cell_cap_;
    const int budget = (boosted ? hard_cap : target) - static_cast<int>(n_);
    const float md = boosted ? std::min(p_.boost_min_distance_px, p_.min_distance_px) : p_.min_distance_px;
    const float min_d2 = md * md;
    const int need = std::min(cap - static_cast<int>(cell_count_[c]), budget);
    if (need <= 0) continue;
    ++stats_.cells_searched;
    const int cx = c % p_.grid_cols, cy = c / p_.grid_cols;
    const int x0 = std::max(cx * cell_w_, p_.border_px), x1 = std::min((cx + 1) * cell_w_, p_.width - p_.border_px);
    const int y0 = std::max(cy * cell_h_, p_.border_px), y1 = std::min((cy + 1) * cell_h_, p_.height - p_.border_px);
    if (x1 <= x0 || y1 <= y0) continue;
    const int rw = x1 - x0, rh = y1 - y0;
    const int gw = rw + 2, gh = rh + 2;
    float* gxx = scratch_.data();
    float* gxy = gxx + gw * gh;
    float* gyy = gxy + gw * gh;
    float* resp = gyy + gw * gh;
    // Gradients (central differences, grey/px) on the region grown by one pixel.
    for (int j = 0; j < gh; ++j) {
      const std::uint8_t* rr = L0.data + static_cast<std::ptrdiff_t>(y0 - 1 + j) * L0.stride + (x0 - 1);
      const std::uint8_t* ru = rr - L0.stride;
      const std::uint8_t* rd = rr + L0.stride;
      for (int i = 0; i < gw; ++i) {
        const float ix = 0.5f * (static_cast<float>(rr[i + 1]) - static_cast<float>(rr[i - 1]));
        const float iy = 0.5f * (static_cast<float>(rd[i]) - static_cast<float>(ru[i]));
        gxx[j * gw + i] = ix * ix;
        gxy[j * gw + i] = ix * iy;
        gyy[j * gw + i] = iy * iy;
      }
    }
    // 3x3 mean structure tensor -> min eigenvalue.
    for (int j = 0; j < rh; ++j) {
      for (int i = 0; i < rw; ++i) {
        float sa = 0, sb = 0, sc = 0;
        for (int dj = 0; dj < 3; ++dj) {
          const int o = (j + dj) * gw + i;
          sa += gxx[o] + gxx[o + 1] + gxx[o + 2];
          sb += gxy[o] + gxy[o + 1] + gxy[o + 2];
          sc += gyy[o] + gyy[o + 1] + gyy[o + 2];
        }
        sa *= 1.f / 9.f;
        sb *= 1.f / 9.f;
        sc *= 1.f / 9.f;
        const float h = 0.5f * (sa - sc);
        resp[j * rw + i] = 0.5f * (sa + sc) - std::sqrt(h * h + sb * sb);
      }
    }
    // 3x3 non-maximum suppression (inside the region) above the threshold.
    std::size_t nc = 0;
    for (int j = 0; j < rh; ++j) {
      for (int i = 0; i < rw; ++i) {
        const float v = resp[j * rw + i];
        if (!(v >= thr)) continue;
        bool is_max = true;
        for (int dj = -1; dj <= 1 && is_max; ++dj) {
          const int jj = j + dj;
          if (jj < 0 || jj >= rh) continue;
          for (int di = -1; di <= 1; ++di) {
            const int ii = i + di;
            if ((di == 0 && dj == 0) || ii < 0 || ii >= rw) continue;
            const float u = resp[jj * rw + ii];
            // Strict on one side so a plateau yields one maximum.
            if (u > v || (u == v && (dj < 0 || (dj == 0 && di < 0)))) {
              is_max = false;
              break;
            }
          }
        }
        if (is_max && nc < cand_.size())
          cand_[nc++] = Candidate{v, static_cast<std::int16_t>(x0 + i), static_cast<std::int16_t>(y0 + j)};
      }
    }
    std::sort(cand_.begin(), cand_.begin() + static_cast<std::ptrdiff_t>(nc),
              [](const Candidate& u, const Candidate& v) { return u.score > v.score || (u.score == v.score && (u.y < v.y || (u.y == v.y && u.x < v.x))); });
    int accepted = 0;
    for (std::size_t k = 0; k < nc && accepted < need && n_ < kMaxFeatures; ++k) {
      const float x = cand_[k].x, y = cand_[k].y;
      if (!far_from_features(x, y, min_d2)) continue;
      TrackedFeature& f = feats_[n_];
      f.id = next_id_++;
      if (next_id_ == 0) next_id_ = 1;  // 2^32 features later; 0 stays "no id"
      f.age = 0;
      f.cur_px = Eigen::Vector2f(x, y);
      f.prev_px = f.cur_px;
      const int fc = cell_of(f.cur_px);
      next_[n_] = head_[fc];
      head_[fc] = static_cast<std::int16_t>(n_);
      ++cell_count_[fc];
      ++n_;
      ++accepted;
      ++stats_.detected;
    }
    if (accepted < need && !boosted) cell_sleep_[c] = static_cast<std::uint8_t>(p_.cell_sleep_frames);
  }
  for (int c = 0; c < cells; ++c)
    if (cell_boost_[c] > 0) --cell_boost_[c];
  rotate_ = (rotate_ + 1) % cells;
}

FeatureStatus FeatureTracker::process(const cv::Mat& grey, const Eigen::Matrix3f* prior_px) {
  if (!initialized_) return FeatureStatus::kNotInitialized;
  if (grey.empty() || grey.type() != CV_8UC1 || grey.cols != p_.width || grey.rows != p_.height || grey.dims != 2)
    return FeatureStatus::kBadImage;
  FeatureStatus status = FeatureStatus::kOk;
  const Eigen::Matrix3f* prior = prior_px;
  if (prior && (!prior->allFinite() || !(std::abs(prior->determinant()) > 1e-12f))) {
    prior = nullptr;
    status = FeatureStatus::kBadPrior;
  }
  stats_ = {};
  const int prev = cur_;
  if (have_prev_) cur_ = 1 - cur_;
  build_pyramid(grey, cur_);

  if (have_prev_) {
    const float lo = static_cast<float>(p_.border_px);
    const float hx = static_cast<float>(p_.width - 1 - p_.border_px), hy = static_cast<float>(p_.height - 1 - p_.border_px);
    const float fb2 = p_.fb_threshold_px * p_.fb_threshold_px;
    std::size_t w = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      const Eigen::Vector2f p = feats_[i].cur_px;
      Eigen::Vector2f q = p;
      if (prior) {
        const Eigen::Vector3f h = (*prior) * Eigen::Vector3f(p.x(), p.y(), 1.f);
        if (std::abs(h.z()) > 1e-9f) {
          const Eigen::Vector2f g(h.x() / h.z(), h.y() / h.z());
          if (finite2(g)) q = g;
        }
      }
      bool ok = track_point(prev, cur_, p, q);
      ok = ok && q.x() >= lo && q.y() >= lo && q.x() <= hx && q.y() <= hy;
      if (ok && p_.forward_backward) {
        Eigen::Vector2f back = p;
        const bool okb = track_point(cur_, prev, q, back, p_.fb_levels);
        if (!okb || (back - p).squaredNorm() > fb2) {
          ok = false;
          ++stats_.lost_fb;
        }
      }
      if (!ok) {
        ++stats_.lost;
        continue;
      }
      TrackedFeature& f = feats_[w++];
      f.id = feats_[i].id;
      f.age = static_cast<std::uint16_t>(std::min<int>(feats_[i].age + 1, 65535));
      f.prev_px = p;
      f.cur_px = q;
    }
    n_ = w;
    stats_.tracked = static_cast<int>(w);
  }
  replenish();
  have_prev_ = true;
  return status;
}

}  // namespace kestrel::algo
