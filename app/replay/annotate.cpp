#include "app/replay/annotate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace kestrel::app::replay {

namespace {
struct Yuv {
  double y, u, v;
};
Yuv to_yuv(Rgb c) {
  const double r = c.r, g = c.g, b = c.b;
  return {16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255.0, 128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255.0,
          128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255.0};
}
cv::Point pt(double x, double y, double s) {
  auto clampi = [](double v) { return static_cast<int>(std::lround(std::clamp(v, -1e5, 1e5))); };
  return {clampi(x * s), clampi(y * s)};
}
}  // namespace

#define KESTREL_PLANES(DRAW)                                                                             \
  do {                                                                                                   \
    const Yuv yuv = to_yuv(c);                                                                           \
    const int cw = (w_ + 1) / 2, ch = (h_ + 1) / 2;                                                      \
    cv::Mat Y(h_, w_, CV_8UC1, f_.y.data()), U(ch, cw, CV_8UC1, f_.u.data()), V(ch, cw, CV_8UC1, f_.v.data()); \
    { cv::Mat& m = Y; const double s = 1.0; const double val = yuv.y; const int th = thickness; DRAW; }   \
    { cv::Mat& m = U; const double s = 0.5; const double val = yuv.u; const int th = std::max(1, thickness / 2); DRAW; } \
    { cv::Mat& m = V; const double s = 0.5; const double val = yuv.v; const int th = std::max(1, thickness / 2); DRAW; } \
  } while (0)

void I420Painter::rect(double x0, double y0, double x1, double y1, Rgb c, int thickness) {
  KESTREL_PLANES(cv::rectangle(m, pt(x0, y0, s), pt(x1, y1, s), cv::Scalar(val), th, cv::LINE_8));
}

void I420Painter::circle(double cx, double cy, int radius, Rgb c, int thickness) {
  KESTREL_PLANES(cv::circle(m, pt(cx, cy, s), std::max(1, static_cast<int>(radius * s)), cv::Scalar(val), th, cv::LINE_8));
}

void I420Painter::line(double x0, double y0, double x1, double y1, Rgb c, int thickness) {
  KESTREL_PLANES(cv::line(m, pt(x0, y0, s), pt(x1, y1, s), cv::Scalar(val), th, cv::LINE_8));
}

void I420Painter::text(double x, double y, const std::string& str, Rgb c, double scale) {
  const int thickness = 1;
  KESTREL_PLANES(cv::putText(m, str, pt(x, y, s), cv::FONT_HERSHEY_SIMPLEX, scale * s, cv::Scalar(val), th, cv::LINE_8));
}

#undef KESTREL_PLANES

}  // namespace kestrel::app::replay
