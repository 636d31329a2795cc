#include "algo/mtt/measurement_window.h"

#include <algorithm>

namespace kestrel::algo::mtt {

bool WindowScan::set(std::size_t j, const Vec2& p, const Mat2& c) {
  const double det = c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0);
  if (!p.allFinite() || !c.allFinite() || !(det > 0.0) || !(c(0, 0) > 0.0)) return false;
  x[j] = static_cast<float>(p.x());
  y[j] = static_cast<float>(p.y());
  const double off = 0.5 * (c(0, 1) + c(1, 0));
  cxx[j] = static_cast<float>(c(0, 0));
  cxy[j] = static_cast<float>(off);
  cyy[j] = static_cast<float>(c(1, 1));
  ixx[j] = static_cast<float>(c(1, 1) / det);
  ixy[j] = static_cast<float>(-off / det);
  iyy[j] = static_cast<float>(c(0, 0) / det);
  return true;
}

MeasurementWindow::MeasurementWindow(std::size_t capacity_scans)
    : capacity_(std::clamp<std::size_t>(capacity_scans, 1, kMaxWindowScans)) {}

void MeasurementWindow::reset(std::size_t capacity_scans) {
  capacity_ = std::clamp<std::size_t>(capacity_scans, 1, kMaxWindowScans);
  clear();
}

bool MeasurementWindow::push_scan(std::int64_t t_ns) {
  const bool evict = size_ == capacity_;
  head_ = (head_ + 1) % capacity_;
  if (!evict) ++size_;
  WindowScan& s = scans_[head_];
  s.t_ns = t_ns;
  s.n = 0;
  s.n_free = 0;
  return evict;
}

std::size_t MeasurementWindow::transform(const Eigen::Matrix3d& H) {
  std::size_t lost = 0;
  for (std::size_t a = 0; a < size_; ++a) {
    WindowScan& s = scan(a);
    for (std::size_t j = 0; j < s.n; ++j) {
      if (s.used[j]) continue;
      Vec2 p = s.pos(j);
      Mat2 c = s.cov(j);
      if (!transform_measurement(H, p, c) || !s.set(j, p, c)) {
        s.mark_used(j);
        ++lost;
      }
    }
  }
  return lost;
}

void MeasurementWindow::inflate(double var) {
  for (std::size_t a = 0; a < size_; ++a) {
    WindowScan& s = scan(a);
    for (std::size_t j = 0; j < s.n; ++j) {
      if (s.used[j]) continue;
      Mat2 c = s.cov(j);
      c.diagonal().array() += var;
      (void)s.set(j, s.pos(j), c);
    }
  }
}

}  // namespace kestrel::algo::mtt
