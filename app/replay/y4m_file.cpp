#include "app/replay/y4m_file.h"

#include <cstdlib>
#include <cstring>

namespace kestrel::app::replay {

Y4mWriter::~Y4mWriter() {
  if (f_) std::fclose(f_);
}

bool Y4mWriter::open(const std::string& path, int w, int h, int fps_num, int fps_den, std::string& err) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    err = "'" + path + "': cannot create the file";
    return false;
  }
  std::fprintf(f_, "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 C420jpeg\n", w, h, fps_num, fps_den);
  return true;
}

bool Y4mWriter::write(const Y4mFrame& fr) {
  if (!f_) return false;
  std::fputs("FRAME\n", f_);
  return std::fwrite(fr.y.data(), 1, fr.y.size(), f_) == fr.y.size() &&
         std::fwrite(fr.u.data(), 1, fr.u.size(), f_) == fr.u.size() &&
         std::fwrite(fr.v.data(), 1, fr.v.size(), f_) == fr.v.size();
}

bool Y4mWriter::close() {
  if (!f_) return true;
  const bool ok = std::fflush(f_) == 0 && !std::ferror(f_);
  std::fclose(f_);
  f_ = nullptr;
  return ok;
}

}  // namespace kestrel::app::replay
