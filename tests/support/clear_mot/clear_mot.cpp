#include "tests/support/clear_mot/clear_mot.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kestrel::test {

std::vector<int> hungarian_min_cost(const std::vector<std::vector<double>>& cost) {
  const std::size_t rows = cost.size();
  const std::size_t cols = rows ? cost[0].size() : 0;
  std::vector<int> out(rows, -1);
  if (rows == 0 || cols == 0) return out;
  // Square problem of size n = rows + cols: real pairs, plus "unmatched" dummies at a cost
  // above any real total so that the number of real matches is maximized first.
  double maxc = 0.0;
  for (const auto& r : cost)
    for (double c : r) maxc = std::max(maxc, c);
  const double big = (maxc + 1.0) * static_cast<double>(rows + cols + 1);
  const double forbidden = big * static_cast<double>(rows + cols + 1);
  const std::size_t n = rows + cols;
  std::vector<std::vector<double>> a(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i < rows && j < cols) a[i][j] = cost[i][j] < 0 ? forbidden : cost[i][j];
      else if (i < rows || j < cols) a[i][j] = big;  // row or column left unmatched
      else a[i][j] = 0.0;                            // dummy-dummy
    }
  }
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0), minv(n + 1);
  std::vector<std::size_t> p(n + 1, 0), way(n + 1, 0);
  std::vector<char> used(n + 1);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = p[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = a[i0 - 1][j - 1] - u[i0] - v[j];
        if (cur < minv[j]) { minv[j] = cur; way[j] = j0; }
        if (minv[j] < delta) { delta = minv[j]; j1 = j; }
      }
      for (std::size_t j = 0; j <= n; ++j) {
        if (used[j]) { u[p[j]] += delta; v[j] -= delta; }
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (std::size_t j = 1; j <= n; ++j) {
    const std::size_t i = p[j] - 1;
    if (i < rows && j - 1 < cols && cost[i][j - 1] >= 0) out[i] = static_cast<int>(j - 1);
  }
  return out;
}

void ClearMot::add_frame(const std::vector<MotPoint>& truth, const std::vector<MotPoint>& hyps) {
  ++s_.frames;
  s_.objects += truth.size();
  for (const MotPoint& h : hyps) ++hyps_[h.id].reported;
  auto dist = [](const MotPoint& a, const MotPoint& b) { return std::hypot(a.x - b.x, a.y - b.y); };
  std::vector<int> match(truth.size(), -1);  // truth index -> hypothesis index
  std::vector<char> hyp_taken(hyps.size(), 0);
  // 1. Keep last frame's correspondences that are still valid.
  for (std::size_t i = 0; i < truth.size(); ++i) {
    auto it = objects_.find(truth[i].id);
    if (it == objects_.end() || it->second.prev_hyp == 0) continue;
    for (std::size_t j = 0; j < hyps.size(); ++j) {
      if (hyps[j].id == it->second.prev_hyp && !hyp_taken[j] && dist(truth[i], hyps[j]) < threshold_) {
        match[i] = static_cast<int>(j);
        hyp_taken[j] = 1;
      }
    }
  }
  // 2. Optimal assignment of the rest.
  std::vector<std::size_t> ri, cj;
  for (std::size_t i = 0; i < truth.size(); ++i)
    if (match[i] < 0) ri.push_back(i);
  for (std::size_t j = 0; j < hyps.size(); ++j)
    if (!hyp_taken[j]) cj.push_back(j);
  if (!ri.empty() && !cj.empty()) {
    std::vector<std::vector<double>> c(ri.size(), std::vector<double>(cj.size(), -1.0));
    for (std::size_t a = 0; a < ri.size(); ++a)
      for (std::size_t b = 0; b < cj.size(); ++b) {
        const double d = dist(truth[ri[a]], hyps[cj[b]]);
        if (d < threshold_) c[a][b] = d;
      }
    const std::vector<int> r = hungarian_min_cost(c);
    for (std::size_t a = 0; a < ri.size(); ++a)
      if (r[a] >= 0) {
        match[ri[a]] = static_cast<int>(cj[static_cast<std::size_t>(r[a])]);
        hyp_taken[cj[static_cast<std::size_t>(r[a])]] = 1;
      }
  }
  // 3. Count.
  for (std::size_t i = 0; i < truth.size(); ++i) {
    auto [it, fresh] = objects_.try_emplace(truth[i].id);
    ObjectState& o = it->second;
    if (fresh) o.first_seen = s_.frames - 1;
    if (match[i] < 0) {
      ++s_.misses;
      o.matched_prev = false;
      o.prev_hyp = 0;
      continue;
    }
    const MotPoint& h = hyps[static_cast<std::size_t>(match[i])];
    ++s_.matches;
    dist_sum_ += dist(truth[i], h);
    ++hyps_[h.id].matched;
    if (o.last_hyp != 0 && o.last_hyp != h.id) ++s_.id_switches;
    if (o.first_matched >= 0 && !o.matched_prev) ++s_.fragmentations;
    if (o.first_matched < 0) o.first_matched = static_cast<long>(s_.frames - 1);
    if (std::find(o.hyps.begin(), o.hyps.end(), h.id) == o.hyps.end()) o.hyps.push_back(h.id);
    o.last_hyp = h.id;
    o.prev_hyp = h.id;
    o.matched_prev = true;
  }
  // Objects absent from this frame lose their "previous" correspondence.
  for (auto& [id, o] : objects_) {
    bool present = false;
    for (const MotPoint& t : truth) present |= t.id == id;
    if (!present) o.prev_hyp = 0;
  }
  for (std::size_t j = 0; j < hyps.size(); ++j)
    if (!hyp_taken[j]) ++s_.false_positives;
}

MotSummary ClearMot::summary() const {
  MotSummary s = s_;
  s.mota = s.objects ? 1.0 - static_cast<double>(s.misses + s.false_positives + s.id_switches) / static_cast<double>(s.objects) : 1.0;
  s.motp = s.matches ? dist_sum_ / static_cast<double>(s.matches) : 0.0;
  return s;
}

double ClearMot::mean_frames_to_first_match() const {
  double sum = 0;
  std::size_t n = 0;
  for (const auto& [id, o] : objects_) {
    if (o.first_matched < 0) continue;
    sum += static_cast<double>(o.first_matched) - static_cast<double>(o.first_seen);
    ++n;
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

std::size_t ClearMot::objects_never_matched() const {
  std::size_t n = 0;
  for (const auto& [id, o] : objects_) n += o.first_matched < 0 ? 1 : 0;
  return n;
}

std::size_t ClearMot::false_hypotheses(double min_fraction) const {
  std::size_t n = 0;
  for (const auto& [id, h] : hyps_)
    if (static_cast<double>(h.matched) < min_fraction * static_cast<double>(h.reported)) ++n;
  return n;
}

std::size_t ClearMot::hypotheses_of_object(std::uint32_t object_id) const {
  auto it = objects_.find(object_id);
  return it == objects_.end() ? 0 : it->second.hyps.size();
}

std::uint32_t ClearMot::current_match(std::uint32_t object_id) const {
  auto it = objects_.find(object_id);
  return it == objects_.end() ? 0 : it->second.prev_hyp;
}

}  // namespace kestrel::test
