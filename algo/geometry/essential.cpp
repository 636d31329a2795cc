#include "algo/geometry/essential.h"

namespace kestrel::algo {

GeometryStatus estimate_essential(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                  const RansacParams& params, EssentialResult& out) {
  out = EssentialResult{};
  out.status = check_ransac_inputs(prev.size(), cur.size(), 5, params);
  if (out.status == GeometryStatus::kOk) out.status = GeometryStatus::kNoConsensus;  // stub
  return out.status;
}
int essential_from_5(const Eigen::Vector2d*, const Eigen::Vector2d*, std::array<Eigen::Matrix3d, 10>&) { return 0; }
double sampson_distance(const Eigen::Matrix3d&, const Eigen::Vector2d&, const Eigen::Vector2d&) { return 0.0; }
std::size_t decompose_essential(const Eigen::Matrix3d&, std::span<const Eigen::Vector2d>,
                                std::span<const Eigen::Vector2d>, const std::uint8_t*, Eigen::Matrix3d& R,
                                Eigen::Vector3d& t) {
  R.setIdentity();
  t.setZero();
  return 0;
}
}  // namespace kestrel::algo
