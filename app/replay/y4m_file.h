// YUV4MPEG2 writer for kestrel-replay's annotated video (host tool; heap allowed): a C420jpeg
// header with the input's size and frame rate, then `FRAME\n` + I420 planes per frame.
// (Reading is hal/replay/y4m_camera.h.)
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace kestrel::app::replay {

struct Y4mFrame {
  std::vector<std::uint8_t> y, u, v;  // I420 planes, tight
};

class Y4mWriter {
 public:
  ~Y4mWriter();
  bool open(const std::string& path, int w, int h, int fps_num, int fps_den, std::string& err);
  bool write(const Y4mFrame& f);
  bool close();

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace kestrel::app::replay
