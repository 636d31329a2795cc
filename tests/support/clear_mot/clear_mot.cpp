#include "tests/support/clear_mot/clear_mot.h"

#include "app/eval/hungarian.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kestrel::test {

std::vector<int> hungarian_min_cost(const std::vector<std::vector<double>>& cost) {
  // One assignment solver for the project: app/eval's (tested against brute force in
  // tests/eval). A negative cost here means "forbidden"; the eval solver takes kForbidden, which
  // dominates every real total, so the number of real matches is maximized first.
  const std::size_t rows = cost.size();
  const std::size_t cols = rows ? cost[0].size() : 0;
  std::vector<int> out(rows, -1);
  if (rows == 0 || cols == 0) return out;
  std::vector<double> flat(rows * cols);
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j)
      flat[i * cols + j] = cost[i][j] < 0 ? app::eval::kForbidden : cost[i][j];
  const std::vector<int> a = app::eval::hungarian(flat, rows, cols);
  for (std::size_t i = 0; i < rows; ++i)
    if (a[i] >= 0 && cost[i][static_cast<std::size_t>(a[i])] >= 0) out[i] = a[i];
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
