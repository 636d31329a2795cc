#include "algo/motion_seg/multi_view.h"

#include <cmath>

namespace kestrel::algo {
namespace {
std::size_t slot_of(std::uint32_t id) {
  std::uint32_t h = id * 2654435761u;  // Knuth multiplicative hash
  return static_cast<std::size_t>(h >> 21) & (kMaxMultiViewFeatures - 1);
}
constexpr int kMaxProbe = 32;
}  // namespace

void MultiViewParallax::reset() {
  table_.fill(Entry{});
  frame_ = 0;
  used_ = 0;
}

const MultiViewParallax::Entry* MultiViewParallax::find(std::uint32_t id) const {
  std::size_t s = slot_of(id);
  for (int k = 0; k < kMaxProbe; ++k, s = (s + 1) & (kMaxMultiViewFeatures - 1))
    if (table_[s].used && table_[s].id == id) return &table_[s];
  return nullptr;
}

MultiViewParallax::Entry* MultiViewParallax::find_or_insert(std::uint32_t id) {
  std::size_t s = slot_of(id);
  Entry* free_slot = nullptr;
  for (int k = 0; k < kMaxProbe; ++k, s = (s + 1) & (kMaxMultiViewFeatures - 1)) {
    Entry& e = table_[s];
    if (e.used && e.id == id) return &e;
    const bool stale = e.used && frame_ - e.last_frame > static_cast<std::uint32_t>(p_.max_age_frames);
    if (!free_slot && (!e.used || stale)) free_slot = &e;
  }
  if (!free_slot) return nullptr;
  if (!free_slot->used) ++used_;
  *free_slot = Entry{};
  free_slot->used = true;
  free_slot->id = id;
  return free_slot;
}

double MultiViewParallax::score(std::uint32_t id) const {
  const Entry* e = find(id);
  if (!e || !(e->weight > 0)) return 0.0;
  return std::fmax(-e->sum_lo, e->sum_hi) / std::sqrt(e->weight);
}

MotionSegStatus MultiViewParallax::update(std::span<const std::uint32_t> ids,
                                          std::span<const ParallaxMeasurement> parallax,
                                          std::span<MotionLabel> labels, MultiViewStats* stats) {
  if (stats) *stats = MultiViewStats{};
  if (ids.size() != parallax.size() || ids.size() != labels.size()) return MotionSegStatus::kSizeMismatch;
  if (!(p_.decay >= 0 && p_.decay < 1) || !(p_.moving_sigmas > 0) || p_.min_frames < 1)
    return MotionSegStatus::kInvalidParams;
  ++frame_;
  const float decay = static_cast<float>(p_.decay);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const ParallaxMeasurement& m = parallax[i];
    if (!m.valid || !m.bounded || !std::isfinite(m.lo_sigmas) || !std::isfinite(m.hi_sigmas) ||
        labels[i] == MotionLabel::kUnknown)
      continue;
    Entry* e = find_or_insert(ids[i]);
    if (!e) {
      if (stats) ++stats->dropped;
      continue;
    }
    // Frames missed since the last observation decay the evidence too.
    const std::uint32_t gap = e->frames > 0 ? frame_ - e->last_frame : 1;
    float d = 1.0f;
    for (std::uint32_t k = 0; k < gap && k < 64; ++k) d *= decay;
    // Clamp one frame's contribution so that a single gross mismatch cannot dominate.
    const float lo = static_cast<float>(std::fmax(-10.0, std::fmin(10.0, m.lo_sigmas)));
    const float hi = static_cast<float>(std::fmax(-10.0, std::fmin(10.0, m.hi_sigmas)));
    e->sum_lo = d * e->sum_lo + lo;
    e->sum_hi = d * e->sum_hi + hi;
    e->weight = d * d * e->weight + 1.0f;
    e->last_frame = frame_;
    if (e->frames < 65535) ++e->frames;
    const float lim = static_cast<float>(p_.moving_sigmas) * std::sqrt(e->weight);
    if (labels[i] != MotionLabel::kMoving && e->frames >= p_.min_frames && (e->sum_lo < -lim || e->sum_hi > lim)) {
      labels[i] = MotionLabel::kMoving;
      if (stats) ++stats->upgraded;
    }
  }
  if (stats) stats->tracked = used_;
  return MotionSegStatus::kOk;
}

}  // namespace kestrel::algo
