#include "algo/frontend/image_difference.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <Eigen/LU>

namespace kestrel::algo {

namespace {
constexpr int kAcc = 11;  // accumulator fields per root
}

bool ImageDifferencer::init(int width, int height, const DifferenceParams& p) {
  if (width < 16 || height < 16 || p.block < 1 || p.block > 32 || p.threshold < 0 || p.threshold > 255 ||
      p.block_min_pixels < 1 || p.block_min_pixels > p.block * p.block || p.min_blob_blocks < 1 ||
      p.max_blob_blocks < p.min_blob_blocks || p.border_px < 0 || 2 * p.border_px >= std::min(width, height))
    return false;
  p_ = p;
  w_ = width;
  h_ = height;
  gw_ = (width + p.block - 1) / p.block;
  gh_ = (height + p.block - 1) / p.block;
  const std::size_t n = static_cast<std::size_t>(gw_) * gh_;
  count_.assign(n, 0);
  invalid_.assign(n, 0);
  raw_.assign(n, 0);
  on_.assign(n, 0);
  parent_.assign(n, 0);
  acc_.assign(n * kAcc, 0.f);
  roots_.assign(kMaxBlobs, 0);
  return true;
}

int ImageDifferencer::find(int i) {
  while (parent_[static_cast<std::size_t>(i)] != i) {
    parent_[static_cast<std::size_t>(i)] = parent_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(i)])];
    i = parent_[static_cast<std::size_t>(i)];
  }
  return i;
}

int ImageDifferencer::run(const std::uint8_t* prev, int prev_stride, const cv::Mat& cur, const Eigen::Matrix3d& H_px,
                          const CameraModel& cam, MeasurementScan& scan) {
  scan.z.clear();
  if (w_ == 0 || prev == nullptr || cur.type() != CV_8UC1 || cur.cols != w_ || cur.rows != h_) return -1;
  if (!H_px.allFinite() || !(std::abs(H_px.determinant()) > 1e-12)) return -1;
  const Eigen::Matrix3d Hi = H_px.inverse();
  if (!Hi.allFinite()) return -1;
  std::fill(count_.begin(), count_.end(), static_cast<std::uint16_t>(0));
  std::fill(invalid_.begin(), invalid_.end(), static_cast<std::uint8_t>(0));
  const int B = p_.block, thr = p_.threshold;
  const float xmax = static_cast<float>(w_ - 1) - 1e-3f, ymax = static_cast<float>(h_ - 1) - 1e-3f;
  const float h00 = static_cast<float>(Hi(0, 0)), h01 = static_cast<float>(Hi(0, 1)), h02 = static_cast<float>(Hi(0, 2));
  const float h10 = static_cast<float>(Hi(1, 0)), h11 = static_cast<float>(Hi(1, 1)), h12 = static_cast<float>(Hi(1, 2));
  const float h20 = static_cast<float>(Hi(2, 0)), h21 = static_cast<float>(Hi(2, 1)), h22 = static_cast<float>(Hi(2, 2));
  for (int y = 0; y < h_; ++y) {
    const int by = y / B;
    std::uint16_t* crow = count_.data() + static_cast<std::size_t>(by) * gw_;
    std::uint8_t* irow = invalid_.data() + static_cast<std::size_t>(by) * gw_;
    const bool border_row = y < p_.border_px || y >= h_ - p_.border_px;
    const std::uint8_t* c = cur.ptr<std::uint8_t>(y);
    float u = h01 * y + h02, v = h11 * y + h12, s = h21 * y + h22;
    for (int x = 0; x < w_; ++x, u += h00, v += h10, s += h20) {
      const int bx = x / B;
      if (border_row || x < p_.border_px || x >= w_ - p_.border_px || !(std::abs(s) > 1e-9f)) {
        irow[bx] = 1;
        continue;
      }
      const float inv = 1.f / s;
      const float px = u * inv, py = v * inv;
      if (!(px >= 0.f && py >= 0.f && px < xmax && py < ymax)) {
        irow[bx] = 1;
        continue;
      }
      const int ix = static_cast<int>(px), iy = static_cast<int>(py);
      const float a = px - static_cast<float>(ix), b = py - static_cast<float>(iy);
      const std::uint8_t* r0 = prev + static_cast<std::ptrdiff_t>(iy) * prev_stride + ix;
      const std::uint8_t* r1 = r0 + prev_stride;
      const float top = r0[0] + a * (static_cast<float>(r0[1]) - r0[0]);
      const float bot = r1[0] + a * (static_cast<float>(r1[1]) - r1[0]);
      const int warped = static_cast<int>(top + b * (bot - top) + 0.5f);
      if (std::abs(static_cast<int>(c[x]) - warped) > thr) ++crow[bx];
    }
  }
  const std::size_t nb = static_cast<std::size_t>(gw_) * gh_;
  for (std::size_t i = 0; i < nb; ++i) raw_[i] = (!invalid_[i] && count_[i] >= p_.block_min_pixels) ? 1 : 0;
  // Closing on the block grid: dilation (the counting threshold above did the opening).
  for (int by = 0; by < gh_; ++by) {
    for (int bx = 0; bx < gw_; ++bx) {
      std::uint8_t v = raw_[static_cast<std::size_t>(by) * gw_ + bx];
      if (!v && p_.dilate) {
        for (int dy = -1; dy <= 1 && !v; ++dy)
          for (int dx = -1; dx <= 1 && !v; ++dx) {
            const int yy = by + dy, xx = bx + dx;
            if (yy >= 0 && yy < gh_ && xx >= 0 && xx < gw_) v = raw_[static_cast<std::size_t>(yy) * gw_ + xx];
          }
      }
      on_[static_cast<std::size_t>(by) * gw_ + bx] = v;
    }
  }
  // 8-connected components by union-find over the block grid.
  for (int by = 0; by < gh_; ++by) {
    for (int bx = 0; bx < gw_; ++bx) {
      const int i = by * gw_ + bx;
      parent_[static_cast<std::size_t>(i)] = i;
      if (!on_[static_cast<std::size_t>(i)]) continue;
      const int nbrs[4][2] = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
      for (const auto& d : nbrs) {
        const int xx = bx + d[0], yy = by + d[1];
        if (xx < 0 || xx >= gw_ || yy < 0) continue;
        const int j = yy * gw_ + xx;
        if (!on_[static_cast<std::size_t>(j)]) continue;
        const int ri = find(i), rj = find(j);
        if (ri != rj) parent_[static_cast<std::size_t>(std::max(ri, rj))] = std::min(ri, rj);
      }
    }
  }
  int nroots = 0;
  for (std::size_t i = 0; i < nb; ++i) {
    if (!on_[i]) continue;
    const int r = find(static_cast<int>(i));
    float* a = acc_.data() + static_cast<std::size_t>(r) * kAcc;
    if (r == static_cast<int>(i)) {
      for (int k = 0; k < kAcc; ++k) a[k] = 0.f;
      a[6] = a[7] = 1e30f;
      a[8] = a[9] = -1e30f;
      if (nroots < kMaxBlobs) roots_[static_cast<std::size_t>(nroots++)] = r;
    }
  }
  for (std::size_t i = 0; i < nb; ++i) {
    if (!on_[i]) continue;
    const int r = find(static_cast<int>(i));
    float* a = acc_.data() + static_cast<std::size_t>(r) * kAcc;
    const float bx = static_cast<float>(static_cast<int>(i) % gw_), by = static_cast<float>(static_cast<int>(i) / gw_);
    const float cx = (bx + 0.5f) * B - 0.5f, cy = (by + 0.5f) * B - 0.5f;
    const float wgt = static_cast<float>(raw_[i] ? count_[i] : 0) + 1e-3f;
    a[0] += wgt;
    a[1] += wgt * cx;
    a[2] += wgt * cy;
    a[3] += wgt * cx * cx;
    a[4] += wgt * cy * cy;
    a[5] += wgt * cx * cy;
    a[6] = std::min(a[6], bx * B);
    a[7] = std::min(a[7], by * B);
    a[8] = std::max(a[8], (bx + 1) * B - 1.f);
    a[9] = std::max(a[9], (by + 1) * B - 1.f);
    a[10] += 1.f;
  }
  // Keep components within the size limits, heaviest first.
  int nk = 0;
  for (int k = 0; k < nroots; ++k) {
    const float* a = acc_.data() + static_cast<std::size_t>(roots_[static_cast<std::size_t>(k)]) * kAcc;
    if (a[10] >= static_cast<float>(p_.min_blob_blocks) && a[10] <= static_cast<float>(p_.max_blob_blocks) && a[0] > 1.f)
      roots_[static_cast<std::size_t>(nk++)] = roots_[static_cast<std::size_t>(k)];
  }
  std::sort(roots_.begin(), roots_.begin() + nk, [&](std::int32_t x, std::int32_t y) {
    const float wx = acc_[static_cast<std::size_t>(x) * kAcc], wy = acc_[static_cast<std::size_t>(y) * kAcc];
    return wx > wy || (wx == wy && x < y);
  });
  const double npp = cam.normalized_per_pixel();
  for (int k = 0; k < nk && !scan.z.full(); ++k) {
    const float* a = acc_.data() + static_cast<std::size_t>(roots_[static_cast<std::size_t>(k)]) * kAcc;
    const double mx = a[1] / a[0], my = a[2] / a[0];
    Eigen::Vector2d c, p0, p1;
    if (cam.unproject(Eigen::Vector2d(mx, my), c) != CameraStatus::kOk) continue;
    if (cam.unproject(Eigen::Vector2d(a[6], a[7]), p0) != CameraStatus::kOk) continue;
    if (cam.unproject(Eigen::Vector2d(a[8], a[9]), p1) != CameraStatus::kOk) continue;
    const double vx = std::max(0.0, a[3] / a[0] - mx * mx), vy = std::max(0.0, a[4] / a[0] - my * my);
    const double cxy = a[5] / a[0] - mx * my;
    const double nblk = a[10];
    Measurement m;
    m.pos = c.cast<float>();
    m.vel.setZero();
    const double sc = npp * npp / nblk, floor = npp * npp * B * B / 12.0;
    m.cov << static_cast<float>(vx * sc + floor), static_cast<float>(cxy * sc), static_cast<float>(cxy * sc),
        static_cast<float>(vy * sc + floor);
    m.box = Box{static_cast<float>(std::min(p0.x(), p1.x())), static_cast<float>(std::min(p0.y(), p1.y())),
                static_cast<float>(std::max(p0.x(), p1.x())), static_cast<float>(std::max(p0.y(), p1.y()))};
    m.support = static_cast<std::uint16_t>(std::min(a[0], 65535.f));
    if (!m.pos.allFinite() || !m.cov.allFinite()) continue;
    (void)scan.z.push_back(m);
  }
  return nk;
}

}  // namespace kestrel::algo
