#include "algo/motion_seg/motion_seg.h"

namespace kestrel::algo {

MotionSegStatus classify_motion(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                const HomographyResult& h, const EssentialResult*, const MotionSegParams&,
                                const MotionContext&, std::span<MotionLabel> labels, MotionSegStats* stats,
                                std::span<ParallaxMeasurement>) {
  if (prev.size() != cur.size() || labels.size() != prev.size()) return MotionSegStatus::kSizeMismatch;
  for (auto& l : labels) l = MotionLabel::kUnknown;
  if (stats) *stats = MotionSegStats{};
  (void)h;
  return MotionSegStatus::kNoHomography;  // stub
}
}  // namespace kestrel::algo
