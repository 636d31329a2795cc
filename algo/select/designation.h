// Designation commands from image coordinates, for every way a target is designated: a ground
// station's MAV_CMD_CAMERA_TRACK_RECTANGLE / TRACK_POINT (image fractions 0..1, top-left
// origin) and kestrel-replay's --select-box / --select-point (pixels). Each gives a
// SelectCommand kSelectBox / kSelectPoint whose box is in normalized (undistorted) image
// coordinates of the camera, the form the vision pipeline takes. Kind kNone when the input is
// not finite, empty or outside the image.
#pragma once
#include "algo/camera/camera_model.h"
#include "algo/select/track_selector.h"

namespace kestrel::algo {

// Box from its top-left corner (x, y) and size (w, h) in pixels.
SelectCommand designate_box_px(const CameraModel& cam, double x, double y, double w, double h);
// Box from its top-left and bottom-right corners as fractions of the image (0..1).
SelectCommand designate_box_01(const CameraModel& cam, double x0, double y0, double x1, double y1);
SelectCommand designate_point_px(const CameraModel& cam, double x, double y);
SelectCommand designate_point_01(const CameraModel& cam, double x, double y);

}  // namespace kestrel::algo
