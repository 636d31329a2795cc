// Drawing on an I420 frame in place (kestrel-replay's annotated video): each primitive is drawn
// on the Y plane at full resolution and on the U and V planes at half resolution with the
// colour's BT.601 limited-range components, so undrawn pixels stay bit-exact. Uses OpenCV
// imgproc drawing on plane headers (no copies). Host tool.
#pragma once
#include <cstdint>
#include <string>

#include "app/replay/y4m_file.h"

namespace kestrel::app::replay {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

class I420Painter {
 public:
  I420Painter(Y4mFrame& f, int width, int height) : f_(f), w_(width), h_(height) {}
  void rect(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void circle(double cx, double cy, int radius, Rgb c, int thickness = 1);
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void text(double x, double y, const std::string& s, Rgb c, double scale = 0.4);

 private:
  Y4mFrame& f_;
  int w_, h_;
};

}  // namespace kestrel::app::replay
