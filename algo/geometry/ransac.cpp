#include "algo/geometry/ransac.h"

namespace kestrel::algo {

const char* to_string(GeometryStatus s) {
  switch (s) {
    case GeometryStatus::kOk: return "ok";
    case GeometryStatus::kTooFewPoints: return "too_few_points";
    case GeometryStatus::kTooManyPoints: return "too_many_points";
    case GeometryStatus::kInvalidParams: return "invalid_params";
    case GeometryStatus::kNonFinite: return "non_finite";
    case GeometryStatus::kDegenerate: return "degenerate";
    case GeometryStatus::kNoConsensus: return "no_consensus";
  }
  return "unknown";
}

GeometryStatus check_ransac_inputs(std::size_t n_prev, std::size_t n_cur, std::size_t minimal,
                                   const RansacParams& p) {
  if (!(std::isfinite(p.threshold) && p.threshold > 0.0) || !(p.confidence > 0.0 && p.confidence < 1.0) ||
      p.max_iterations < 1 || p.min_iterations < 0)
    return GeometryStatus::kInvalidParams;
  if (n_prev != n_cur || n_prev < minimal) return GeometryStatus::kTooFewPoints;
  if (n_prev > kMaxCorrespondences) return GeometryStatus::kTooManyPoints;
  return GeometryStatus::kOk;
}

}  // namespace kestrel::algo
