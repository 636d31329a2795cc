#include "algo/frontend/clustering.h"

#include <algorithm>
#include <cmath>

namespace kestrel::algo {

int FeatureClusterer::find(int i) {
  while (parent_[i] != i) {
    parent_[i] = parent_[parent_[i]];  // path halving
    i = parent_[i];
  }
  return i;
}

std::size_t FeatureClusterer::run(const ClusterInput* pts, std::size_t n, float dt_s, const ClusterParams& p,
                                  MeasurementScan& scan) {
  scan.z.clear();
  n_ = std::min(n, kMaxFeatures);
  for (std::size_t i = 0; i < n_; ++i) {
    parent_[i] = static_cast<std::int16_t>(i);
    label_[i] = -1;
    root_count_[i] = 0;
    root_slot_[i] = -1;
    order_[i] = static_cast<std::int16_t>(i);
  }
  if (n_ == 0 || !(dt_s > 0.f) || !(p.radius > 0.f)) return 0;
  // Sweep in x order: only pairs with |dx| < radius can link.
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(n_),
            [&](std::int16_t a, std::int16_t b) { return pts[a].pos.x() < pts[b].pos.x() || (pts[a].pos.x() == pts[b].pos.x() && a < b); });
  const float r2 = p.radius * p.radius;
  const bool far = p.far_radius > p.radius && p.flow_tol > 0.f;
  const float reach = far ? p.far_radius : p.radius;
  const float rf2 = p.far_radius * p.far_radius, tol2 = p.flow_tol * p.flow_tol;
  for (std::size_t a = 0; a < n_; ++a) {
    const int i = order_[a];
    for (std::size_t b = a + 1; b < n_; ++b) {
      const int j = order_[b];
      const float dx = pts[j].pos.x() - pts[i].pos.x();
      if (dx >= reach) break;
      const float dy = pts[j].pos.y() - pts[i].pos.y();
      const float d2 = dx * dx + dy * dy;
      if (d2 < r2 || (far && d2 < rf2 && (pts[j].flow - pts[i].flow).squaredNorm() < tol2)) {
        const int ri = find(i), rj = find(j);
        if (ri != rj) parent_[std::max(ri, rj)] = static_cast<std::int16_t>(std::min(ri, rj));
      }
    }
  }
  for (std::size_t i = 0; i < n_; ++i) ++root_count_[find(static_cast<int>(i))];
  // Qualifying roots, largest first; keep at most kMaxMeasurements.
  std::size_t nr = 0;
  for (std::size_t i = 0; i < n_; ++i)
    if (parent_[i] == static_cast<std::int16_t>(i) && root_count_[i] >= p.min_size) order_[nr++] = static_cast<std::int16_t>(i);
  const std::size_t found = nr;
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(nr),
            [&](std::int16_t a, std::int16_t b) { return root_count_[a] > root_count_[b] || (root_count_[a] == root_count_[b] && a < b); });
  nr = std::min(nr, kMaxMeasurements);
  struct Acc {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, fx = 0, fy = 0;
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    int n = 0;
  };
  std::array<Acc, kMaxMeasurements> acc{};
  for (std::size_t s = 0; s < nr; ++s) root_slot_[order_[s]] = static_cast<std::int16_t>(s);
  for (std::size_t i = 0; i < n_; ++i) {
    const int s = root_slot_[find(static_cast<int>(i))];
    if (s < 0) continue;
    Acc& a = acc[static_cast<std::size_t>(s)];
    const double x = pts[i].pos.x(), y = pts[i].pos.y();
    a.sx += x;
    a.sy += y;
    a.sxx += x * x;
    a.sxy += x * y;
    a.syy += y * y;
    a.fx += pts[i].flow.x();
    a.fy += pts[i].flow.y();
    a.x0 = std::min(a.x0, pts[i].pos.x());
    a.y0 = std::min(a.y0, pts[i].pos.y());
    a.x1 = std::max(a.x1, pts[i].pos.x());
    a.y1 = std::max(a.y1, pts[i].pos.y());
    ++a.n;
  }
  std::array<std::int16_t, kMaxMeasurements> out_index{};
  for (std::size_t s = 0; s < nr; ++s) {
    out_index[s] = -1;
    const Acc& a = acc[s];
    if (a.n < p.min_size || (a.x1 - a.x0) > p.max_extent || (a.y1 - a.y0) > p.max_extent) continue;
    const double inv = 1.0 / a.n;
    const double mx = a.sx * inv, my = a.sy * inv;
    // Sample covariance of the members (n - 1), divided by n: uncertainty of the centroid.
    const double den = a.n > 1 ? 1.0 / (a.n - 1) : 1.0;
    const double cxx = std::max(0.0, (a.sxx - a.n * mx * mx) * den), cyy = std::max(0.0, (a.syy - a.n * my * my) * den);
    const double cxy = (a.sxy - a.n * mx * my) * den;
    Measurement m;
    m.pos = Eigen::Vector2f(static_cast<float>(mx + p.box_weight * (0.5 * (a.x0 + a.x1) - mx)),
                            static_cast<float>(my + p.box_weight * (0.5 * (a.y0 + a.y1) - my)));
    m.vel = Eigen::Vector2f(static_cast<float>(a.fx * inv / dt_s), static_cast<float>(a.fy * inv / dt_s));
    m.cov << static_cast<float>(cxx * inv) + p.cov_floor, static_cast<float>(cxy * inv),
        static_cast<float>(cxy * inv), static_cast<float>(cyy * inv) + p.cov_floor;
    m.box = Box{a.x0, a.y0, a.x1, a.y1};
    m.support = static_cast<std::uint16_t>(std::min(a.n, 65535));
    m.vel_valid = true;
    if (!m.pos.allFinite() || !m.vel.allFinite() || !m.cov.allFinite()) continue;
    out_index[s] = static_cast<std::int16_t>(scan.z.size());
    (void)scan.z.push_back(m);
  }
  for (std::size_t i = 0; i < n_; ++i) {
    const int s = root_slot_[find(static_cast<int>(i))];
    label_[i] = s < 0 ? static_cast<std::int16_t>(-1) : out_index[static_cast<std::size_t>(s)];
  }
  return found;
}

}  // namespace kestrel::algo
