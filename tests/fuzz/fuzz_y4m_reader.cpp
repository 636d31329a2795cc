// libFuzzer target: the Y4M reader/camera over arbitrary bytes (as an in-memory file). Frames
// up to 256x256 are read into a colour buffer; statuses must be defined and frame counters
// consecutive; timestamps must not go backwards.
#include <cstddef>
#include <cstdint>

#include "hal/replay/y4m_camera.h"

using namespace kestrel::hal;
using namespace kestrel::hal::replay;

namespace {
StaticFrameBuffer<256, 256, true> g_colour;
StaticFrameBuffer<256, 256, false> g_grey;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Y4mCamera cam;
  if (cam.open_memory(data, size, 0) != CameraStatus::kOk) {
    if (cam.last_error()[0] == '\0') __builtin_trap();  // an error must say why
    return 0;
  }
  const CameraInfo info = cam.info();
  if (info.width <= 0 || info.height <= 0 || !(info.fps > 0)) __builtin_trap();
  FrameBuffer& buf = (size % 2) ? static_cast<FrameBuffer&>(g_colour) : static_cast<FrameBuffer&>(g_grey);
  std::uint64_t expect = 0;
  std::int64_t last_t = -1;
  for (int i = 0; i < 64; ++i) {
    const CameraStatus s = cam.grab(buf, 0);
    if (s == CameraStatus::kOk) {
      const FrameView& v = buf.view();
      if (v.frame_counter != expect++ || v.t_ns < last_t || v.width != info.width) __builtin_trap();
      last_t = v.t_ns;
      continue;
    }
    if (s == CameraStatus::kError && cam.last_error()[0] == '\0') __builtin_trap();
    if (s != CameraStatus::kEndOfStream && s != CameraStatus::kError &&
        s != CameraStatus::kBufferTooSmall) {
      __builtin_trap();
    }
    break;
  }
  return 0;
}
