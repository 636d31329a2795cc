#include "algo/select/designation.h"

#include <algorithm>
#include <cmath>

namespace kestrel::algo {

SelectCommand designate_box_px(const CameraModel& cam, double x, double y, double w, double h) {
  SelectCommand c;
  if (!cam.valid() || !(std::isfinite(x) && std::isfinite(y) && std::isfinite(w) && std::isfinite(h)) || !(w > 0) || !(h > 0))
    return c;
  const double W = cam.intrinsics().width, H = cam.intrinsics().height;
  const double x0 = std::max(x, 0.0), y0 = std::max(y, 0.0), x1 = std::min(x + w, W), y1 = std::min(y + h, H);
  if (!(x1 - x0 >= 1.0 && y1 - y0 >= 1.0)) return c;
  // Corners and edge midpoints, undistorted: the box around them.
  Box b{1e9f, 1e9f, -1e9f, -1e9f};
  const double xs[3] = {x0, 0.5 * (x0 + x1), x1}, ys[3] = {y0, 0.5 * (y0 + y1), y1};
  for (double px : xs)
    for (double py : ys) {
      Eigen::Vector2d n;
      if (cam.unproject({px, py}, n) != CameraStatus::kOk) return c;
      b.x0 = std::min(b.x0, static_cast<float>(n.x()));
      b.y0 = std::min(b.y0, static_cast<float>(n.y()));
      b.x1 = std::max(b.x1, static_cast<float>(n.x()));
      b.y1 = std::max(b.y1, static_cast<float>(n.y()));
    }
  c.kind = SelectCommand::Kind::kSelectBox;
  c.box = b;
  return c;
}

SelectCommand designate_box_01(const CameraModel& cam, double x0, double y0, double x1, double y1) {
  if (!cam.valid()) return {};
  const double W = cam.intrinsics().width, H = cam.intrinsics().height;
  return designate_box_px(cam, x0 * W, y0 * H, (x1 - x0) * W, (y1 - y0) * H);
}

SelectCommand designate_point_px(const CameraModel& cam, double x, double y) {
  SelectCommand c;
  if (!cam.valid() || !std::isfinite(x) || !std::isfinite(y) || x < 0 || y < 0 || x > cam.intrinsics().width ||
      y > cam.intrinsics().height)
    return c;
  Eigen::Vector2d n;
  if (cam.unproject({x, y}, n) != CameraStatus::kOk) return c;
  c.kind = SelectCommand::Kind::kSelectPoint;
  c.box = Box{static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.x()), static_cast<float>(n.y())};
  return c;
}

SelectCommand designate_point_01(const CameraModel& cam, double x, double y) {
  if (!cam.valid()) return {};
  return designate_point_px(cam, x * cam.intrinsics().width, y * cam.intrinsics().height);
}

}  // namespace kestrel::algo
