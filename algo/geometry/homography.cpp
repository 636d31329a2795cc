#include "algo/geometry/homography.h"

namespace kestrel::algo {

GeometryStatus estimate_homography(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                   const RansacParams& params, HomographyResult& out) {
  out = HomographyResult{};
  out.status = check_ransac_inputs(prev.size(), cur.size(), 4, params);
  if (out.status == GeometryStatus::kOk) out.status = GeometryStatus::kNoConsensus;  // stub
  return out.status;
}
bool homography_from_4(const Eigen::Vector2d*, const Eigen::Vector2d*, Eigen::Matrix3d& H) {
  H.setIdentity();
  return false;
}
double homography_transfer_error(const Eigen::Matrix3d& H, const Eigen::Vector2d& p, const Eigen::Vector2d& c) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return (q.hnormalized() - c).norm();
}
}  // namespace kestrel::algo
