#include "algo/features/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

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
constexpr int kMaxWindowPadded = ((kMaxLkWindow * kMaxLkWindow + 7) & ~7) + 8;  // + 8: tail zeroed by one vector store

// LK arithmetic is fixed point (the idea of OpenCV's LK, which uses 14-bit weights in int32):
//  - bilinear weights in 1/256 summing to 256 exactly, so a sample of 8-bit pixels is at most
//    255 * 256 = 65280 and fits uint16: 8 samples per 128-bit vector (SSE2 / NEON);
//  - window grey levels with kFrac = 4 fractional bits (<= 4080 < 2^12);
//  - gradients (Scharr / 32 of the template) in 1/32 grey/px (|g| <= 127.5 grey/px -> <= 4081);
//  - sums of products in int32 over chunks of kChunk samples: 128 * 4081 * 4080 < 2^31, then int64.
// Vectors are GCC/clang vector extensions (lowered to SSE2 on x86-64, NEON on aarch64/armhf, or
// scalar code elsewhere); every lane computes exactly what the scalar fallback computes.
constexpr int kFrac = 4;
constexpr float kGreyPerUnit = 1.f / static_cast<float>(1 << kFrac);  // window value unit
constexpr float kGradPerUnit = 1.f / 32.f;                             // gradient unit, grey/px
constexpr int kChunk = 128;

typedef std::uint8_t u8x8 __attribute__((vector_size(8)));
typedef std::uint8_t u8x16 __attribute__((vector_size(16)));
typedef std::uint64_t u64x2 __attribute__((vector_size(16)));
typedef std::uint16_t u16x8 __attribute__((vector_size(16)));
typedef std::int16_t i16x8 __attribute__((vector_size(16)));

// 8 pixels widened to uint16 lanes: one 64-bit load and an interleave with zero (punpcklbw /
// zip1), which compilers emit for this shuffle but not for __builtin_convertvector.
inline u16x8 load_u8x8(const std::uint8_t* p) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::uint64_t x;
  std::memcpy(&x, p, sizeof x);
  const u64x2 t = {x, 0};
  const u8x16 z = {};
  return reinterpret_cast<u16x8>(__builtin_shufflevector(reinterpret_cast<u8x16>(t), z, 0, 16, 1, 17, 2, 18, 3, 19, 4,
                                                         20, 5, 21, 6, 22, 7, 23));
#else
  u8x8 v;
  std::memcpy(&v, p, sizeof v);
  return __builtin_convertvector(v, u16x8);
#endif
}
inline i16x8 load_i16x8(const std::int16_t* p) {
  i16x8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store_i16x8(std::int16_t* p, i16x8 v) { std::memcpy(p, &v, sizeof v); }

// Bilinear weights for a window whose top-left sample is at (x, y): integer corner and four
// weights in 1/256 (each rounded, the largest absorbing the rounding so that they sum to 256).
// The same weights hold for every pixel of the window.
struct Bilinear {
  int ix, iy;
  std::uint16_t w00, w01, w10, w11;
};
inline Bilinear bilinear_at(float x, float y) {
  Bilinear b;
  const float fx = std::floor(x), fy = std::floor(y);
  b.ix = static_cast<int>(fx);
  b.iy = static_cast<int>(fy);
  const float a = x - fx, c = y - fy;
  int w[4] = {static_cast<int>((1.f - a) * (1.f - c) * 256.f + 0.5f), static_cast<int>(a * (1.f - c) * 256.f + 0.5f),
              static_cast<int>((1.f - a) * c * 256.f + 0.5f), static_cast<int>(a * c * 256.f + 0.5f)};
  int big = 0;
  for (int k = 1; k < 4; ++k)
    if (w[k] > w[big]) big = k;
  w[big] += 256 - (w[0] + w[1] + w[2] + w[3]);
  b.w00 = static_cast<std::uint16_t>(w[0]);
  b.w01 = static_cast<std::uint16_t>(w[1]);
  b.w10 = static_cast<std::uint16_t>(w[2]);
  b.w11 = static_cast<std::uint16_t>(w[3]);
  return b;
}

// True if an n x n bilinear window with top-left integer corner (ix, iy) stays inside the
// addressable (padded) area of the level.
inline bool window_inside(const FeatureTracker::Level& L, int pad, int ix, int iy, int n) {
  return ix >= -pad && iy >= -pad && ix + n + 1 <= L.w + pad && iy + n + 1 <= L.h + pad;
}

// n bilinear samples of rows r0/r1 (weights b) -> out, kFrac fractional bits. Reads r0/r1[0..n].
inline void sample8(const std::uint8_t* r0, const std::uint8_t* r1, const Bilinear& b, std::int16_t* out) {
  const u16x8 v = load_u8x8(r0) * b.w00 + load_u8x8(r0 + 1) * b.w01 + load_u8x8(r1) * b.w10 + load_u8x8(r1 + 1) * b.w11;
  store_i16x8(out, reinterpret_cast<i16x8>((v + static_cast<std::uint16_t>(1 << (7 - kFrac))) >> (8 - kFrac)));
}
inline void sample_row(const std::uint8_t* r0, const std::uint8_t* r1, const Bilinear& b, int n, std::int16_t* out) {
  if (n >= 8 && n <= 16) {  // the usual windows (11, 13, 15): two vectors, the second ending at n
    sample8(r0, r1, b, out);
    sample8(r0 + n - 8, r1 + n - 8, b, out + n - 8);
    return;
  }
  if (n >= 8) {
    // 8 lanes at a time; the last vector is moved back to end at n (overlaps, never over-reads).
    for (int i = 0;; i += 8) {
      if (i > n - 8) i = n - 8;
      const u16x8 v = load_u8x8(r0 + i) * b.w00 + load_u8x8(r0 + i + 1) * b.w01 + load_u8x8(r1 + i) * b.w10 +
                      load_u8x8(r1 + i + 1) * b.w11;
      store_i16x8(out + i, reinterpret_cast<i16x8>((v + static_cast<std::uint16_t>(1 << (7 - kFrac))) >> (8 - kFrac)));
      if (i == n - 8) break;
    }
    return;
  }
  for (int i = 0; i < n; ++i)
    out[i] = static_cast<std::int16_t>((b.w00 * r0[i] + b.w01 * r0[i + 1] + b.w10 * r1[i] + b.w11 * r1[i + 1] +
                                        (1 << (7 - kFrac))) >> (8 - kFrac));
}

// rows x w bilinear samples whose top-left source pixel is src (row pitch stride) -> out (row
// pitch w). Reads source rows 0..rows, columns 0..w. For w <= 15 (little endian) each source row
// is loaded once as 16 bytes and widened to its pixels 0..15 and 1..16 (two vectors each), used
// as the bottom row of one output row and the top row of the next: the same lanes as sample_row,
// about half the loads. This path writes up to 16 - w values past the end of each output row
// (the next row overwrites them; out needs 16 - w values of slack after rows * w).
inline void sample_block(const std::uint8_t* src, std::ptrdiff_t stride, const Bilinear& b, int w, int rows,
                         std::int16_t* out) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  if (w >= 8 && w <= 15) {
    const u8x16 z = {};
    u16x8 a0, a1, c0, c1;  // source row: pixels 0..7, 8..15 (a) and 1..8, 9..16 (c)
    auto widen = [&](const std::uint8_t* r, u16x8& lo, u16x8& hi, u16x8& slo, u16x8& shi) {
      u8x16 v;
      std::memcpy(&v, r, sizeof v);
      const u8x16 sv = __builtin_shufflevector(v, z, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16);
      lo = reinterpret_cast<u16x8>(__builtin_shufflevector(v, z, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23));
      hi = reinterpret_cast<u16x8>(__builtin_shufflevector(v, z, 8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31));
      slo = reinterpret_cast<u16x8>(__builtin_shufflevector(sv, z, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23));
      shi = reinterpret_cast<u16x8>(__builtin_shufflevector(sv, z, 8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31));
    };
    widen(src, a0, a1, c0, c1);
    const std::uint16_t rnd = static_cast<std::uint16_t>(1 << (7 - kFrac));
    for (int j = 0; j < rows; ++j) {
      u16x8 b0, b1, d0, d1;
      widen(src + (j + 1) * stride, b0, b1, d0, d1);
      const u16x8 v0 = a0 * b.w00 + c0 * b.w01 + b0 * b.w10 + d0 * b.w11;
      const u16x8 v1 = a1 * b.w00 + c1 * b.w01 + b1 * b.w10 + d1 * b.w11;
      store_i16x8(out + j * w, reinterpret_cast<i16x8>((v0 + rnd) >> (8 - kFrac)));
      store_i16x8(out + j * w + 8, reinterpret_cast<i16x8>((v1 + rnd) >> (8 - kFrac)));
      a0 = b0;
      a1 = b1;
      c0 = d0;
      c1 = d1;
    }
    return;
  }
#endif
  for (int j = 0; j < rows; ++j) {
    const std::uint8_t* r0 = src + j * stride;
    sample_row(r0, r0 + stride, b, w, out + j * w);
  }
}

// n x n window of level L at b -> flat out[n * n], zero-padded to a multiple of 8.
inline void sample_window(const FeatureTracker::Level& L, const Bilinear& b, int n, std::int16_t* out) {
  sample_block(L.data + static_cast<std::ptrdiff_t>(b.iy) * L.stride + b.ix, L.stride, b, n, n, out);
  store_i16x8(out + n * n, i16x8{});  // zero padding up to the next multiple of 8 (after sample_block's slack)
}

// Scharr / 32 in gradient units from kFrac values, exact floor((raw + 8) / 16) without int16
// overflow: raw = A + 2 B with A = 3 (d0 + d2) (|A| <= 24480), B = 5 d1 (|B| <= 20400).
inline std::int16_t scharr_unit(int d0, int d1, int d2) {
  return static_cast<std::int16_t>((((3 * (d0 + d2)) >> 1) + 5 * d1 + 4) >> 3);
}
inline i16x8 scharr_unit(i16x8 d0, i16x8 d1, i16x8 d2) {
  return ((((d0 + d2) * static_cast<std::int16_t>(3)) >> 1) + d1 * static_cast<std::int16_t>(5) + static_cast<std::int16_t>(4)) >> 3;
}

// Gradients and centre of 8 template columns starting at column i of rows t0, t1, t2.
inline void gradients8(const std::int16_t* t0, const std::int16_t* t1, const std::int16_t* t2, std::int16_t* T,
                       std::int16_t* X, std::int16_t* Y) {
  const i16x8 a0 = load_i16x8(t0), a1 = load_i16x8(t0 + 1), a2 = load_i16x8(t0 + 2);
  const i16x8 b0 = load_i16x8(t1), b1 = load_i16x8(t1 + 1), b2 = load_i16x8(t1 + 2);
  const i16x8 c0 = load_i16x8(t2), c1 = load_i16x8(t2 + 1), c2 = load_i16x8(t2 + 2);
  store_i16x8(X, scharr_unit(a2 - a0, b2 - b0, c2 - c0));
  store_i16x8(Y, scharr_unit(c0 - a0, c1 - a1, c2 - a2));
  store_i16x8(T, b1);
}

// Template centre T and gradients Ix, Iy (flat n x n, zero-padded to a multiple of 8) from the
// m x m (m = n + 2) sampled template t.
inline void template_gradients(const std::int16_t* t, int n, std::int16_t* T, std::int16_t* Ix, std::int16_t* Iy) {
  const int m = n + 2;
  for (int j = 0; j < n; ++j) {
    const std::int16_t* t0 = t + j * m;
    const std::int16_t* t1 = t0 + m;
    const std::int16_t* t2 = t1 + m;
    std::int16_t* T_ = T + j * n;
    std::int16_t* X = Ix + j * n;
    std::int16_t* Y = Iy + j * n;
    if (n >= 8) {
      // 8 columns at a time, the last vector moved back to end at n (two vectors for n <= 16).
      for (int i = 0;; i += 8) {
        if (i > n - 8) i = n - 8;
        gradients8(t0 + i, t1 + i, t2 + i, T_ + i, X + i, Y + i);
        if (i == n - 8) break;
      }
      continue;
    }
    for (int i = 0; i < n; ++i) {
      X[i] = scharr_unit(t0[i + 2] - t0[i], t1[i + 2] - t1[i], t2[i + 2] - t2[i]);
      Y[i] = scharr_unit(t2[i] - t0[i], t2[i + 1] - t0[i + 1], t2[i + 2] - t0[i + 2]);
      T_[i] = t1[i + 1];
    }
  }
  store_i16x8(T + n * n, i16x8{});  // zero padding up to the next multiple of 8
  store_i16x8(Ix + n * n, i16x8{});
  store_i16x8(Iy + n * n, i16x8{});
}

// Structure tensor sums (gradient units^2) over nn (multiple of 8) samples.
inline void structure_sums(const std::int16_t* Ix, const std::int16_t* Iy, int nn, std::int64_t& a11, std::int64_t& a12,
                           std::int64_t& a22) {
  a11 = a12 = a22 = 0;
  for (int c0 = 0; c0 < nn; c0 += kChunk) {
    const int ce = std::min(nn, c0 + kChunk);
    std::int32_t s11 = 0, s12 = 0, s22 = 0;
    for (int k = c0; k < ce; ++k) {
      s11 += Ix[k] * Ix[k];
      s12 += Ix[k] * Iy[k];
      s22 += Iy[k] * Iy[k];
    }
    a11 += s11;
    a12 += s12;
    a22 += s22;
  }
}

// Mismatch sums over nn (multiple of 8) samples: sum Ix e, sum Iy e and, if WithAbs, sum |e|,
// with e = J - T.
template <bool WithAbs>
inline void mismatch_sums(const std::int16_t* __restrict J, const std::int16_t* __restrict T, const std::int16_t* __restrict Ix,
                          const std::int16_t* __restrict Iy, int nn, std::int64_t& b1, std::int64_t& b2, std::int64_t& sabs) {
  b1 = b2 = sabs = 0;
  for (int c0 = 0; c0 < nn; c0 += kChunk) {
    const int ce = std::min(nn, c0 + kChunk);
    std::int32_t s1 = 0, s2 = 0, sa = 0;
    for (int k = c0; k < ce; ++k) {
      const std::int16_t e = static_cast<std::int16_t>(J[k] - T[k]);  // |e| <= 4080
      s1 += Ix[k] * e;
      s2 += Iy[k] * e;
      if constexpr (WithAbs) sa += static_cast<std::int16_t>(e < 0 ? -e : e);
    }
    b1 += s1;
    b2 += s2;
    sabs += sa;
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
                  std::isfinite(p.fb_gate_px) && p.fb_gate_px >= 0 && p.fb_gate_min_neighbours >= 1 &&
                  p.fb_gate_min_neighbours <= 64 &&
                  p.fb_threshold_px > 0 && std::isfinite(p.min_eigen) && p.min_eigen > 0 &&
                  std::isfinite(p.min_distance_px) && p.min_distance_px >= 0 && p.border_px >= 2 &&
                  2 * p.border_px < std::min(p.width, p.height) && p.cell_sleep_frames >= 0 &&
                  p.cell_sleep_frames <= 250 && p.boost_factor >= 1 && p.boost_factor <= 64 &&
                  std::isfinite(p.boost_min_distance_px) && p.boost_min_distance_px >= 0 && p.boost_extra_features >= 0 &&
                  p.boost_frames >= 0 && p.boost_frames <= 250 && p.refresh_cells >= 0 && p.refresh_cells <= kMaxGridCells;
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
  // Detection scratch: 3 gradient-product planes of (cell+2)^2, one response plane (with its frame) and 3 column-sum rows.
  const std::size_t plane = static_cast<std::size_t>(cell_w_ + 2) * (cell_h_ + 2);
  scratch_.assign(4 * plane + 3 * static_cast<std::size_t>(cell_w_ + 2), 0.f);
  flags_.assign(static_cast<std::size_t>(cell_w_), 0);
  cand_.assign(static_cast<std::size_t>(cell_w_) * cell_h_, Candidate{0, 0, 0});
  row16_.assign(static_cast<std::size_t>(p.width + 2 * pad_ + 4), 0);
  cell_sleep_.fill(0);
  cell_boost_.fill(0);
  for (std::size_t i = 0; i < kMaxFeatures; ++i) slot_[i] = static_cast<std::uint16_t>(i);
  tmpl_valid_.fill(0);
  // Template cache for every feature the tracker can hold (target + boost extras).
  tmpl_slots_ = static_cast<std::size_t>(std::min(static_cast<int>(kMaxFeatures), p.target_features + p.boost_extra_features));
  tmpl_len_ = static_cast<std::size_t>(((p.lk_window * p.lk_window + 7) & ~7) + 8);
  tmpl_store_.assign(tmpl_slots_ * 3 * tmpl_len_, 0);
  tmpl_sums_.assign(tmpl_slots_ * 3, 0);
  n_ = 0;
  have_prev_ = false;
  cur_ = 0;
  rotate_ = 0;
  refresh_rotate_ = 0;
  drop_.fill(0);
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
  // [1 2 1] x [1 2 1] / 16, decimated by 2, in integers: column sums <= 1020, row sums <= 16320
  // fit uint16; (S + 8) >> 4 rounds half up. Reads src columns/rows -1 .. 2w (inside the pad).
  std::uint16_t* row = row16_.data();
  for (int l = 1; l < p_.pyramid_levels; ++l) {
    const Level& s = lv[l - 1];
    Level& d = lv[l];
    const int sw = 2 * d.w + 1;  // source columns -1 .. 2 d.w - 1
    for (int y = 0; y < d.h; ++y) {
      const std::uint8_t* r0 = s.data + static_cast<std::ptrdiff_t>(2 * y - 1) * s.stride - 1;
      const std::uint8_t* r1 = r0 + s.stride;
      const std::uint8_t* r2 = r1 + s.stride;
      for (int x = 0; x < sw; ++x) row[x] = static_cast<std::uint16_t>(r0[x] + 2 * r1[x] + r2[x]);
      std::uint8_t* o = d.data + static_cast<std::ptrdiff_t>(y) * d.stride;
      int x = 0;
      // 8 outputs per step: even / odd source columns split by shuffles (reads row[2x .. 2x + 16]).
      for (; x + 8 <= d.w; x += 8) {
        u16x8 a, b;
        std::memcpy(&a, row + 2 * x, sizeof a);
        std::memcpy(&b, row + 2 * x + 8, sizeof b);
        const u16x8 even = __builtin_shufflevector(a, b, 0, 2, 4, 6, 8, 10, 12, 14);
        const u16x8 odd = __builtin_shufflevector(a, b, 1, 3, 5, 7, 9, 11, 13, 15);
        const u16x8 last = {row[2 * x + 16], 0, 0, 0, 0, 0, 0, 0};
        const u16x8 next = __builtin_shufflevector(even, last, 1, 2, 3, 4, 5, 6, 7, 8);
        const u16x8 v = (even + odd * static_cast<std::uint16_t>(2) + next + static_cast<std::uint16_t>(8)) >> 4;
        const u8x8 v8 = __builtin_convertvector(v, u8x8);
        std::memcpy(o + x, &v8, sizeof v8);
      }
      for (; x < d.w; ++x)
        o[x] = static_cast<std::uint8_t>((row[2 * x] + 2 * row[2 * x + 1] + row[2 * x + 2] + 8) >> 4);
    }
    replicate_border(d, pad_);
  }
}

FeatureTracker::Tmpl FeatureTracker::tmpl_of_slot(std::uint16_t s) {
  std::int16_t* base = tmpl_store_.data() + static_cast<std::size_t>(s) * 3 * tmpl_len_;
  return Tmpl{base, base + tmpl_len_, base + 2 * tmpl_len_, tmpl_sums_.data() + static_cast<std::size_t>(s) * 3};
}

bool FeatureTracker::track_point(int a, int b, const Eigen::Vector2f& p, Eigen::Vector2f& q, int levels,
                                 const Tmpl* tmpl_in, const Tmpl* tmpl_out) const {
  const int n = p_.lk_window, r = n / 2, m = n + 2;
  const int nn = n * n, nnp = (nn + 7) & ~7;
  alignas(16) std::int16_t tmpl[kMaxTemplate * kMaxTemplate + 16];  // + 16: sample_block's slack
  alignas(16) std::int16_t T[kMaxWindowPadded], Ix[kMaxWindowPadded], Iy[kMaxWindowPadded], J[kMaxWindowPadded];
  const int L = levels > 0 ? std::min(levels, p_.pyramid_levels) : p_.pyramid_levels;
  float scale = 1.f / static_cast<float>(1 << (L - 1));
  Eigen::Vector2f d = (q - p) * scale;
  const float eps2 = p_.lk_epsilon_px * p_.lk_epsilon_px;
  const float inv_n = 1.f / static_cast<float>(nn);
  const float g2 = kGradPerUnit * kGradPerUnit;                 // (grey/px)^2 per unit^2
  const float min_eig_units = p_.lk_min_eigen / g2;             // threshold in unit^2 (mean over the window)
  const float max_sabs = p_.lk_max_residual / kGreyPerUnit * static_cast<float>(nn);
  for (int l = L - 1; l >= 0; --l, scale *= 2.f) {
    const Level& I0 = pyr_[a][l];
    const Level& I1 = pyr_[b][l];
    const Eigen::Vector2f pl = p * scale;
    const std::int16_t *pT = T, *pIx = Ix, *pIy = Iy;
    std::int64_t i11, i12, i22;
    if (l == 0 && tmpl_in) {  // computed by the previous frame's backward track at this very position
      pT = tmpl_in->T;
      pIx = tmpl_in->Ix;
      pIy = tmpl_in->Iy;
      i11 = tmpl_in->sums[0];
      i12 = tmpl_in->sums[1];
      i22 = tmpl_in->sums[2];
    } else {
      const Bilinear bt = bilinear_at(pl.x() - static_cast<float>(r + 1), pl.y() - static_cast<float>(r + 1));
      if (!window_inside(I0, pad_, bt.ix, bt.iy, m)) return false;
      sample_block(I0.data + static_cast<std::ptrdiff_t>(bt.iy) * I0.stride + bt.ix, I0.stride, bt, m, m, tmpl);
      std::int16_t *oT = T, *oIx = Ix, *oIy = Iy;
      if (l == 0 && tmpl_out) {
        oT = tmpl_out->T;
        oIx = tmpl_out->Ix;
        oIy = tmpl_out->Iy;
      }
      template_gradients(tmpl, n, oT, oIx, oIy);
      structure_sums(oIx, oIy, nnp, i11, i12, i22);
      if (l == 0 && tmpl_out) {
        tmpl_out->sums[0] = i11;
        tmpl_out->sums[1] = i12;
        tmpl_out->sums[2] = i22;
      }
      pT = oT;
      pIx = oIx;
      pIy = oIy;
    }
    // In units^2; the Gauss-Newton step below is unit-free up to the factor kGradPerUnit / kGreyPerUnit.
    const double d11 = static_cast<double>(i11), d12 = static_cast<double>(i12), d22 = static_cast<double>(i22);
    const double ddet = d11 * d22 - d12 * d12;
    const float min_eig =
        static_cast<float>(0.5 * ((d11 + d22) - std::sqrt((d11 - d22) * (d11 - d22) + 4.0 * d12 * d12))) * inv_n;
    if (!(min_eig >= min_eig_units) || !(ddet > 1.0)) {
      if (l == 0) return false;
      d *= 2.f;
      continue;
    }
    // delta [px] = -G^-1 b with G in grad_unit^2 and b in grad_unit * grey_unit.
    const float a11 = static_cast<float>(d11), a12 = static_cast<float>(d12), a22 = static_cast<float>(d22);
    const float inv_det = static_cast<float>((kGreyPerUnit / kGradPerUnit) / ddet);
    Eigen::Vector2f ql = pl + d;
    Eigen::Vector2f prev_delta(0, 0);
    std::int64_t sabs = 0;
    for (int it = 0; it < p_.lk_max_iterations; ++it) {
      const Bilinear bj = bilinear_at(ql.x() - static_cast<float>(r), ql.y() - static_cast<float>(r));
      if (!window_inside(I1, pad_, bj.ix, bj.iy, n)) return false;
      sample_window(I1, bj, n, J);
      std::int64_t ib1, ib2;
      if (l == 0)
        mismatch_sums<true>(J, pT, pIx, pIy, nnp, ib1, ib2, sabs);  // the residual test needs sum |e| at level 0 only
      else
        mismatch_sums<false>(J, pT, pIx, pIy, nnp, ib1, ib2, sabs);
      const float b1 = static_cast<float>(ib1), b2 = static_cast<float>(ib2);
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
    if (l == 0 && !(static_cast<float>(sabs) <= max_sabs)) return false;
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

int FeatureTracker::thinning_victim(int c) const {
  // The feature of cell c closest to another one of the cell (the younger of that pair; equal ages:
  // the newer id): the most redundant one of a full cell paying for a refresh corner.
  int best_i = -1, best_j = -1;
  float best_d2 = 0.f;
  for (int i = head_[c]; i >= 0; i = next_[i]) {
    if (drop_[i]) continue;
    for (int j = next_[i]; j >= 0; j = next_[j]) {
      if (drop_[j]) continue;
      const float dx = feats_[i].cur_px.x() - feats_[j].cur_px.x(), dy = feats_[i].cur_px.y() - feats_[j].cur_px.y();
      const float d2 = dx * dx + dy * dy;
      if (best_i < 0 || d2 < best_d2) {
        best_i = i;
        best_j = j;
        best_d2 = d2;
      }
    }
  }
  if (best_i < 0) {  // zero or one live feature
    for (int i = head_[c]; i >= 0; i = next_[i])
      if (!drop_[i]) return i;
    return -1;
  }
  const TrackedFeature& a = feats_[best_i];
  const TrackedFeature& b = feats_[best_j];
  if (a.age != b.age) return a.age < b.age ? best_i : best_j;
  return a.id > b.id ? best_i : best_j;
}

void FeatureTracker::compact_dropped() {
  std::size_t w = 0, nd = 0;
  std::array<std::uint16_t, kMaxFeatures>& freed = freed_;
  for (std::size_t i = 0; i < n_; ++i) {
    if (drop_[i]) {
      drop_[i] = 0;
      freed[nd++] = slot_[i];
      continue;
    }
    slot_[w] = slot_[i];
    feats_[w++] = feats_[i];
  }
  for (std::size_t k = 0; k < nd; ++k) slot_[w + k] = freed[k];  // slot_ stays a permutation
  n_ = w;
}

void FeatureTracker::prune_excess() {
  // Over the target (boosted corners left behind): drop the youngest features of over-full,
  // non-boosted cells until the target holds again. (Youngest, not closest first: around a car
  // that stopped, the ground corners detected during the boost are younger than the car's own;
  // thinning by spacing would strip the car, whose corners sit closest together.)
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
  compact_dropped();
  link_cells();
}

int FeatureTracker::detect_in_cell(int c, int need, float min_d2) {
  ++stats_.cells_searched;
  const Level& L0 = pyr_[cur_][0];
  const float thr = p_.min_eigen;
  const int cx = c % p_.grid_cols, cy = c / p_.grid_cols;
  const int x0 = std::max(cx * cell_w_, p_.border_px), x1 = std::min((cx + 1) * cell_w_, p_.width - p_.border_px);
  const int y0 = std::max(cy * cell_h_, p_.border_px), y1 = std::min((cy + 1) * cell_h_, p_.height - p_.border_px);
  if (x1 <= x0 || y1 <= y0) return 0;
  const int rw = x1 - x0, rh = y1 - y0;
  const int gw = rw + 2, gh = rh + 2;
  const std::size_t plane = static_cast<std::size_t>(cell_w_ + 2) * static_cast<std::size_t>(cell_h_ + 2);
  float* gxx = scratch_.data();
  float* gxy = gxx + plane;
  float* gyy = gxy + plane;
  // Responses with a one-pixel frame of -inf (pitch rw + 2): the frame never blocks a maximum,
  // exactly as the neighbours outside the region are skipped.
  float* resp = gyy + plane;
  const int rp = rw + 2;
  float* vxx = resp + plane;
  float* vxy = vxx + gw;
  float* vyy = vxy + gw;
  // Gradients (central differences, grey/px) on the region grown by one pixel. Loops are plain
  // per-row SIMD loops (restrict pointers); every lane computes what the scalar code computes.
  for (int j = 0; j < gh; ++j) {
    const std::uint8_t* rr = L0.data + static_cast<std::ptrdiff_t>(y0 - 1 + j) * L0.stride + (x0 - 1);
    const std::uint8_t* ru = rr - L0.stride;
    const std::uint8_t* rd = rr + L0.stride;
    float* __restrict pxx = gxx + j * gw;
    float* __restrict pxy = gxy + j * gw;
    float* __restrict pyy = gyy + j * gw;
#pragma omp simd
    for (int i = 0; i < gw; ++i) {
      const float ix = 0.5f * (static_cast<float>(rr[i + 1]) - static_cast<float>(rr[i - 1]));
      const float iy = 0.5f * (static_cast<float>(rd[i]) - static_cast<float>(ru[i]));
      pxx[i] = ix * ix;
      pxy[i] = ix * iy;
      pyy[i] = iy * iy;
    }
  }
  // 3x3 mean structure tensor -> min eigenvalue: column sums of three rows, then row sums (the
  // products are multiples of 1/4 below 2^15, so every float sum is exact in any order).
  constexpr float kNegInf = -std::numeric_limits<float>::infinity();
  std::fill(resp, resp + rp, kNegInf);
  std::fill(resp + static_cast<std::ptrdiff_t>(rh + 1) * rp, resp + static_cast<std::ptrdiff_t>(rh + 2) * rp, kNegInf);
  for (int j = 0; j < rh; ++j) {
    const float* __restrict a0 = gxx + j * gw;
    const float* __restrict b0 = gxy + j * gw;
    const float* __restrict c0 = gyy + j * gw;
    float* __restrict sxx = vxx;
    float* __restrict sxy = vxy;
    float* __restrict syy = vyy;
#pragma omp simd
    for (int i = 0; i < gw; ++i) {
      sxx[i] = a0[i] + a0[i + gw] + a0[i + 2 * gw];
      sxy[i] = b0[i] + b0[i + gw] + b0[i + 2 * gw];
      syy[i] = c0[i] + c0[i + gw] + c0[i + 2 * gw];
    }
    float* __restrict out = resp + (j + 1) * rp + 1;
    out[-1] = kNegInf;
    out[rw] = kNegInf;
#pragma omp simd
    for (int i = 0; i < rw; ++i) {
      const float sa = (sxx[i] + sxx[i + 1] + sxx[i + 2]) * (1.f / 9.f);
      const float sb = (sxy[i] + sxy[i + 1] + sxy[i + 2]) * (1.f / 9.f);
      const float sc = (syy[i] + syy[i + 1] + syy[i + 2]) * (1.f / 9.f);
      const float h = 0.5f * (sa - sc);
      out[i] = 0.5f * (sa + sc) - std::sqrt(h * h + sb * sb);
    }
  }
  // 3x3 non-maximum suppression above the threshold, strict towards the earlier neighbours (row
  // above, left) so that a plateau yields one maximum: flags per row (SIMD), then the candidates.
  std::size_t nc = 0;
  std::uint8_t* __restrict flag = flags_.data();
  for (int j = 0; j < rh; ++j) {
    const float* __restrict up = resp + j * rp + 1;
    const float* __restrict mid = up + rp;
    const float* __restrict dn = mid + rp;
#pragma omp simd
    for (int i = 0; i < rw; ++i) {
      const float v = mid[i];
      const bool m = (v >= thr) & (v > up[i - 1]) & (v > up[i]) & (v > up[i + 1]) & (v > mid[i - 1]) &
                     (v >= mid[i + 1]) & (v >= dn[i - 1]) & (v >= dn[i]) & (v >= dn[i + 1]);
      flag[i] = m ? 1 : 0;
    }
    for (int i = 0; i < rw; ++i)
      if (flag[i] && nc < cand_.size())
        cand_[nc++] = Candidate{mid[i], static_cast<std::int16_t>(x0 + i), static_cast<std::int16_t>(y0 + j)};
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
    drop_[n_] = 0;
    tmpl_valid_[slot_[n_]] = 0;
    ++cell_count_[fc];
    ++n_;
    ++accepted;
    ++stats_.detected;
  }
  return accepted;
}

int FeatureTracker::donor_cell() const {
  // The most populated cell at or above its share (and >= 2: a donor is never emptied, so it
  // never becomes a refresh cell itself), not boosted. Ties: rotation order.
  const int cells = p_.grid_cols * p_.grid_rows;
  const int min_count = std::max(cell_cap_, 2);
  int best = -1;
  for (int step = 0; step < cells; ++step) {
    const int c = (rotate_ + step) % cells;
    if (cell_boost_[c] > 0 || cell_count_[c] < min_count) continue;
    if (best < 0 || cell_count_[c] > cell_count_[best]) best = c;
  }
  return best;
}

void FeatureTracker::replenish() {
  const int cells = p_.grid_cols * p_.grid_rows;
  link_cells();
  prune_excess();
  for (int c = 0; c < cells; ++c)
    if (cell_sleep_[c] > 0) --cell_sleep_[c];
  std::fill(searched_.begin(), searched_.begin() + cells, static_cast<std::uint8_t>(0));

  const int target = p_.target_features;
  const int hard_cap = std::min(static_cast<int>(kMaxFeatures), target + p_.boost_extra_features);
  // Recovery (e.g. after a blank frame): below half the target, sleeping cells are searched too.
  const bool recovery = 2 * static_cast<int>(n_) < target;
  // 1. Budgeted fill (up to the target; boosted cells up to hard_cap), emptiest cells first: cells
  //    are visited by fill level (features / their cap, in units of the normal share), each level
  //    in rotation order, so that an empty cell (new ground at the image edge, a target in a
  //    textureless area) is not starved by cells that only miss one feature.
  //    Within a level, a normal cell gets at most its fair part of the remaining budget (ceil of
  //    budget / cells left at the level): 500 features over 192 cells of share 3 leave no cell
  //    empty instead of filling 166 cells and starving the last 26.
  auto eligible = [&](int c, int lvl, int& cap) {
    const bool boosted = cell_boost_[c] > 0;
    cap = boosted ? cell_cap_ * p_.boost_factor : cell_cap_;
    const int count = static_cast<int>(cell_count_[c]);
    if (searched_[c] || count >= cap || (count * cell_cap_) / cap != lvl) return false;
    return !(cell_sleep_[c] > 0 && !recovery && !boosted);
  };
  for (int lvl = 0; lvl < cell_cap_ && static_cast<int>(n_) < hard_cap; ++lvl) {
    int left = 0, cap = 0;
    for (int c = 0; c < cells; ++c)
      if (eligible(c, lvl, cap) && cell_boost_[c] == 0) ++left;
    for (int step = 0; step < cells && static_cast<int>(n_) < hard_cap; ++step) {
      const int c = (rotate_ + step) % cells;
      if (!eligible(c, lvl, cap)) continue;
      const bool boosted = cell_boost_[c] > 0;
      const int count = static_cast<int>(cell_count_[c]);
      const int budget = (boosted ? hard_cap : target) - static_cast<int>(n_);
      int need = std::min(cap - count, budget);
      if (!boosted) {
        if (left > 0) need = std::min(need, (budget + left - 1) / left);
        --left;
      }
      if (need <= 0) continue;
      searched_[c] = 1;
      const float md = boosted ? std::min(p_.boost_min_distance_px, p_.min_distance_px) : p_.min_distance_px;
      const int accepted = detect_in_cell(c, need, md * md);
      if (accepted < need && !boosted) cell_sleep_[c] = static_cast<std::uint8_t>(p_.cell_sleep_frames);
    }
  }
  // 2. Refresh sweep: with the target reached, nothing above is searched however long a cell has
  //    been empty (hover: nothing is lost, nothing is detected), so a target that enters or moves
  //    in a poorly covered area never gets a corner. Up to refresh_cells cells holding less than
  //    half their share are searched per frame anyway (round robin, sleeping cells skipped), and
  //    each corner found is paid for by one feature of the most populated full cell (donor_cell,
  //    thinning_victim): coverage moves to where it is missing, the total stays at the target.
  //    Not in recovery (every cell was just searched).
  if (p_.refresh_cells > 0 && !recovery && static_cast<int>(n_) >= target) {
    int done = 0, dropped = 0, last = -1;
    for (int step = 0; step < cells && done < p_.refresh_cells; ++step) {
      const int c = (refresh_rotate_ + step) % cells;
      if (searched_[c] || cell_boost_[c] > 0 || cell_sleep_[c] > 0) continue;
      const int count = static_cast<int>(cell_count_[c]);
      if (count > 0) continue;
      const int room = hard_cap - (static_cast<int>(n_) - dropped);
      const int need = std::min(cell_cap_ - count, room);
      if (need <= 0) break;
      searched_[c] = 1;
      last = c;
      ++done;
      const float md = p_.min_distance_px;
      const int accepted = detect_in_cell(c, need, md * md);
      stats_.refreshed += accepted;
      if (accepted < need) cell_sleep_[c] = static_cast<std::uint8_t>(p_.cell_sleep_frames);
      for (int k = 0; k < accepted && static_cast<int>(n_) - dropped > target; ++k) {
        const int d = donor_cell();
        if (d < 0) break;
        const int v = thinning_victim(d);
        if (v < 0) break;
        drop_[v] = 1;
        --cell_count_[d];
        ++dropped;
        ++stats_.pruned;
      }
    }
    if (last >= 0) refresh_rotate_ = (last + 1) % cells;
    if (dropped > 0) compact_dropped();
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
    // 1. Forward tracks.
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
      const std::uint16_t sl = slot_[i];
      const bool cached = sl < tmpl_slots_ && tmpl_valid_[sl];
      const Tmpl tc = cached ? tmpl_of_slot(sl) : Tmpl{};
      bool ok = track_point(prev, cur_, p, q, 0, cached ? &tc : nullptr);
      ok = ok && q.x() >= lo && q.y() >= lo && q.x() <= hx && q.y() <= hy;
      fwd_[i] = q;
      fwd_ok_[i] = ok ? 1 : 0;
    }
    // 2. Forward-backward check, on level 0 only where the track agrees with its neighbours (fb_gate_px).
    if (p_.forward_backward) {
      const bool gate = p_.fb_gate_px > 0.f;
      if (gate) {
        // Features tracked forward, linked per grid cell of their position in k-1 (head_/next_
        // are rebuilt by replenish()).
        const int cells = p_.grid_cols * p_.grid_rows;
        std::fill(head_.begin(), head_.begin() + cells, static_cast<std::int16_t>(-1));
        for (std::size_t i = 0; i < n_; ++i) {
          if (!fwd_ok_[i]) continue;
          const int c = cell_of(feats_[i].cur_px);
          next_[i] = head_[c];
          head_[c] = static_cast<std::int16_t>(i);
        }
      }
      const float gate2 = p_.fb_gate_px * p_.fb_gate_px;
      constexpr int kMaxNeighbours = 64;
      float ndx[kMaxNeighbours], ndy[kMaxNeighbours];
      for (std::size_t i = 0; i < n_; ++i) {
        if (!fwd_ok_[i]) continue;
        const Eigen::Vector2f p = feats_[i].cur_px;
        const Eigen::Vector2f q = fwd_[i];
        int levels = p_.fb_levels;
        if (gate) {
          const int c = cell_of(p);
          const int cx = c % p_.grid_cols, cy = c / p_.grid_cols;
          int k = 0;
          for (int yy = std::max(0, cy - 1); yy <= std::min(p_.grid_rows - 1, cy + 1) && k < kMaxNeighbours; ++yy)
            for (int xx = std::max(0, cx - 1); xx <= std::min(p_.grid_cols - 1, cx + 1) && k < kMaxNeighbours; ++xx)
              for (int j = head_[yy * p_.grid_cols + xx]; j >= 0 && k < kMaxNeighbours; j = next_[j]) {
                if (static_cast<std::size_t>(j) == i) continue;
                ndx[k] = fwd_[j].x() - feats_[j].cur_px.x();
                ndy[k] = fwd_[j].y() - feats_[j].cur_px.y();
                ++k;
              }
          if (k >= p_.fb_gate_min_neighbours) {
            std::nth_element(ndx, ndx + k / 2, ndx + k);
            std::nth_element(ndy, ndy + k / 2, ndy + k);
            const float ex = q.x() - p.x() - ndx[k / 2], ey = q.y() - p.y() - ndy[k / 2];
            if (ex * ex + ey * ey <= gate2) {
              ++stats_.fb_short;
              levels = 1;
            }
          }
        }
        Eigen::Vector2f back = p;
        const std::uint16_t sl = slot_[i];
        const Tmpl tc = sl < tmpl_slots_ ? tmpl_of_slot(sl) : Tmpl{};
        const bool okb = track_point(cur_, prev, q, back, levels, nullptr, sl < tmpl_slots_ ? &tc : nullptr);
        if (!okb || (back - p).squaredNorm() > fb2) {
          fwd_ok_[i] = 0;
          ++stats_.lost_fb;
        }
      }
    }
    // 3. Compaction. A kept feature's slot holds its level-0 template at cur_px (written by its
    //    backward track) when the forward-backward check ran; a failed feature's slot is freed.
    std::size_t w = 0, nd = 0;
    std::array<std::uint16_t, kMaxFeatures>& freed = freed_;
    for (std::size_t i = 0; i < n_; ++i) {
      if (!fwd_ok_[i]) {
        ++stats_.lost;
        freed[nd++] = slot_[i];
        continue;
      }
      tmpl_valid_[slot_[i]] = p_.forward_backward ? 1 : 0;
      slot_[w] = slot_[i];
      const Eigen::Vector2f p = feats_[i].cur_px;
      TrackedFeature& f = feats_[w++];
      f.id = feats_[i].id;
      f.age = static_cast<std::uint16_t>(std::min<int>(feats_[i].age + 1, 65535));
      f.prev_px = p;
      f.cur_px = fwd_[i];
    }
    for (std::size_t k = 0; k < nd; ++k) slot_[w + k] = freed[k];
    n_ = w;
    stats_.tracked = static_cast<int>(w);
  }
  replenish();
  have_prev_ = true;
  return status;
}

}  // namespace kestrel::algo
