// Y4M camera: 4:2:0 variants and mono, X tags and frame parameters skipped, odd sizes, frame
// rate and timestamps from F, clean end of stream, clear errors for malformed files, file and
// memory sources, the real UAV123 car14 clip when present, allocation-free grab.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "hal/replay/y4m_camera.h"
#include "rtos_shim/clock/clock.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal;
using namespace kestrel::hal::replay;
using Bytes = std::vector<std::uint8_t>;

namespace {

std::uint8_t luma(int k, int x, int y) { return static_cast<std::uint8_t>(x * 5 + y * 3 + k * 17); }
std::uint8_t chroma(int k, int x, int y, int plane) { return static_cast<std::uint8_t>(x + 2 * y + 40 * plane + k); }

Bytes make_y4m(const std::string& header, int w, int h, int frames, bool mono,
               const std::string& frame_params = "") {
  Bytes b(header.begin(), header.end());
  b.push_back('\n');
  for (int k = 0; k < frames; ++k) {
    const std::string fl = "FRAME" + frame_params + "\n";
    b.insert(b.end(), fl.begin(), fl.end());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) b.push_back(luma(k, x, y));
    }
    if (!mono) {
      for (int pl = 0; pl < 2; ++pl) {
        for (int y = 0; y < (h + 1) / 2; ++y) {
          for (int x = 0; x < (w + 1) / 2; ++x) b.push_back(chroma(k, x, y, pl));
        }
      }
    }
  }
  return b;
}

bool frame_matches(const FrameView& v, int k, bool check_chroma) {
  for (int y = 0; y < v.height; ++y) {
    for (int x = 0; x < v.width; ++x) {
      if (v.at(x, y) != luma(k, x, y)) return false;
    }
  }
  if (check_chroma) {
    for (int y = 0; y < (v.height + 1) / 2; ++y) {
      for (int x = 0; x < (v.width + 1) / 2; ++x) {
        if (v.u[y * v.chroma_stride + x] != chroma(k, x, y, 0)) return false;
        if (v.v[y * v.chroma_stride + x] != chroma(k, x, y, 1)) return false;
      }
    }
  }
  return true;
}

}  // namespace

TEST_CASE("Y4M 4:2:0 variants decode with chroma, timestamps from F", "[y4m]") {
  for (const char* cs : {"C420jpeg", "C420paldv", "C420mpeg2", "C420", ""}) {
    const std::string hdr = std::string("YUV4MPEG2 W7 H5 F30000:1001 It A1:1 ") + cs + " XYSCSS=420JPEG XFOO";
    const Bytes data = make_y4m(hdr, 7, 5, 3, false, " Ixyz XBAR=1");
    Y4mCamera cam;
    REQUIRE(cam.open_memory(data.data(), data.size(), 1000) == CameraStatus::kOk);
    REQUIRE(cam.info().width == 7);
    REQUIRE(cam.info().height == 5);
    REQUIRE(cam.info().fps == Approx(29.97f).epsilon(1e-4));
    REQUIRE(cam.info().chroma == ChromaLayout::kI420);
    auto buf = std::make_unique<StaticFrameBuffer<8, 8, true>>();
    for (int k = 0; k < 3; ++k) {
      REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
      REQUIRE(buf->view().frame_counter == static_cast<std::uint64_t>(k));
      REQUIRE(buf->view().t_ns == 1000 + std::llround(k * 1e9 * 1001.0 / 30000.0));
      REQUIRE(frame_matches(buf->view(), k, true));
    }
    REQUIRE(cam.grab(*buf, 0) == CameraStatus::kEndOfStream);
    REQUIRE(cam.grab(*buf, 0) == CameraStatus::kEndOfStream);
  }
}

TEST_CASE("Y4M mono and grey-only buffers", "[y4m]") {
  const Bytes mono = make_y4m("YUV4MPEG2 W16 H9 F10:1 Cmono", 16, 9, 2, true);
  Y4mCamera cam;
  REQUIRE(cam.open_memory(mono.data(), mono.size()) == CameraStatus::kOk);
  REQUIRE(cam.info().chroma == ChromaLayout::kNone);
  auto buf = std::make_unique<StaticFrameBuffer<16, 9, true>>();
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
  REQUIRE(buf->view().chroma == ChromaLayout::kNone);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
  REQUIRE(frame_matches(buf->view(), 1, false));
  REQUIRE(buf->view().t_ns == 100'000'000);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kEndOfStream);

  // 4:2:0 file into a grey-only buffer: chroma skipped, next frame still aligned.
  const Bytes c420 = make_y4m("YUV4MPEG2 W16 H9 F10:1 C420", 16, 9, 3, false);
  REQUIRE(cam.open_memory(c420.data(), c420.size()) == CameraStatus::kOk);
  auto grey = std::make_unique<StaticFrameBuffer<16, 9>>();
  for (int k = 0; k < 3; ++k) {
    REQUIRE(cam.grab(*grey, 0) == CameraStatus::kOk);
    REQUIRE(frame_matches(grey->view(), k, false));
  }
  // Too small a buffer: refused, nothing consumed.
  REQUIRE(cam.open_memory(c420.data(), c420.size()) == CameraStatus::kOk);
  auto small = std::make_unique<StaticFrameBuffer<8, 8>>();
  REQUIRE(cam.grab(*small, 0) == CameraStatus::kBufferTooSmall);
  REQUIRE(cam.grab(*grey, 0) == CameraStatus::kOk);
  REQUIRE(frame_matches(grey->view(), 0, false));
}

TEST_CASE("Malformed Y4M files give a clear status and message", "[y4m]") {
  struct Case {
    std::string text;
    Y4mStatus want;
    const char* needle;
  };
  const Bytes good = make_y4m("YUV4MPEG2 W4 H4 F25:1", 4, 4, 1, false);
  std::vector<Case> cases = {
      {"", Y4mStatus::kBadMagic, "empty"},
      {"YUV4MPEG W4 H4 F25:1\n", Y4mStatus::kBadMagic, "signature"},
      {"YUV4MPEG2W4 H4 F25:1\n", Y4mStatus::kBadMagic, "signature"},
      {"YUV4MPEG2 W4 H4 F25:1", Y4mStatus::kBadHeader, "end of line"},
      {"YUV4MPEG2 H4 F25:1\n", Y4mStatus::kBadHeader, "W or H"},
      {"YUV4MPEG2 W0 H4 F25:1\n", Y4mStatus::kBadHeader, "W (width)"},
      {"YUV4MPEG2 W4x H4 F25:1\n", Y4mStatus::kBadHeader, "W (width)"},
      {"YUV4MPEG2 W99999 H4 F25:1\n", Y4mStatus::kBadHeader, "W (width)"},
      {"YUV4MPEG2 W4 H4\n", Y4mStatus::kBadHeader, "F (frame rate)"},
      {"YUV4MPEG2 W4 H4 F25:0\n", Y4mStatus::kBadHeader, "F (frame rate)"},
      {"YUV4MPEG2 W4 H4 F25\n", Y4mStatus::kBadHeader, "F (frame rate)"},
      {"YUV4MPEG2 W4 H4 F25:1 C444\n", Y4mStatus::kUnsupported, "colourspace"},
      {"YUV4MPEG2 W4 H4 F25:1 C420p10\n", Y4mStatus::kUnsupported, "colourspace"},
      {"YUV4MPEG2 W4 H4 F25:1 Q7\n", Y4mStatus::kBadHeader, "unknown tag"},
      {"YUV4MPEG2 W4 H4 F25:1 X" + std::string(2000, 'a') + "\n", Y4mStatus::kBadHeader, "1024"},
  };
  for (const Case& c : cases) {
    Y4mCamera cam;
    const auto* p = reinterpret_cast<const std::uint8_t*>(c.text.data());
    INFO(c.text.substr(0, 60));
    REQUIRE(cam.open_memory(p, c.text.size()) == CameraStatus::kError);
    REQUIRE(cam.last_status() == c.want);
    REQUIRE(std::string(cam.last_error()).find(c.needle) != std::string::npos);
  }
  auto buf = std::make_unique<StaticFrameBuffer<4, 4, true>>();
  // Truncated frame.
  Bytes trunc(good.begin(), good.end() - 3);
  Y4mCamera cam;
  REQUIRE(cam.open_memory(trunc.data(), trunc.size()) == CameraStatus::kOk);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kError);
  REQUIRE(cam.last_status() == Y4mStatus::kTruncated);
  REQUIRE(std::string(cam.last_error()).find("truncated") != std::string::npos);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kError);  // sticky
  // Bad FRAME marker.
  Bytes bad = good;
  const std::string hdr = "YUV4MPEG2 W4 H4 F25:1\n";
  bad[hdr.size() + 1] = 'X';
  REQUIRE(cam.open_memory(bad.data(), bad.size()) == CameraStatus::kError);  // the first FRAME line is read at open
  REQUIRE(cam.last_status() == Y4mStatus::kBadFrame);
  // Missing file.
  REQUIRE(cam.open("/nonexistent/kestrel.y4m") == CameraStatus::kError);
  REQUIRE(std::string(cam.last_error()).find("cannot open") != std::string::npos);
}

TEST_CASE("Y4M from a file: buffered and direct reads stay aligned", "[y4m]") {
  // 100x70 frames (> 4 KiB luma: direct reads) and 3x3 frames (buffered).
  for (int w : {100, 3}) {
    const int h = w == 100 ? 70 : 3;
    const Bytes data = make_y4m("YUV4MPEG2 W" + std::to_string(w) + " H" + std::to_string(h) + " F15:1 C420jpeg", w, h, 5, false);
    char path[] = "/tmp/kestrel_y4m_XXXXXX";
    const int fd = mkstemp(path);
    REQUIRE(fd >= 0);
    REQUIRE(write(fd, data.data(), data.size()) == static_cast<ssize_t>(data.size()));
    close(fd);
    Y4mCamera cam;
    REQUIRE(cam.open(path) == CameraStatus::kOk);
    auto buf = std::make_unique<StaticFrameBuffer<100, 70, true>>();
    for (int k = 0; k < 5; ++k) {
      REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
      REQUIRE(frame_matches(buf->view(), k, true));
    }
    REQUIRE(cam.grab(*buf, 0) == CameraStatus::kEndOfStream);
    unlink(path);
  }
}

TEST_CASE("Y4M grab is allocation-free", "[y4m][alloc]") {
  const Bytes data = make_y4m("YUV4MPEG2 W32 H24 F30:1", 32, 24, 20, false);
  Y4mCamera cam;
  REQUIRE(cam.open_memory(data.data(), data.size()) == CameraStatus::kOk);
  auto buf = std::make_unique<StaticFrameBuffer<32, 24, true>>();
  int n = 0;
  REQUIRE_NO_ALLOC(while (cam.grab(*buf, 0) == CameraStatus::kOk) ++n);
  REQUIRE(n == 20);
}

TEST_CASE("The real UAV123 car14 clip reads completely", "[y4m][real]") {
  const char* candidates[] = {KESTREL_SHARED_DIR "/data/real/uav123_car14/car14_640x360_420_10fps_120f.y4m"};
  const char* path = nullptr;
  for (const char* c : candidates) {
    if (access(c, R_OK) == 0) {
      path = c;
      break;
    }
  }
  if (path == nullptr) {
    WARN("car14 clip not found; skipped");
    return;
  }
  Y4mCamera cam;
  REQUIRE(cam.open(path) == CameraStatus::kOk);
  REQUIRE(cam.info().width == 640);
  REQUIRE(cam.info().height == 360);
  REQUIRE(cam.info().fps == Approx(10));
  REQUIRE(std::string(cam.header().colourspace) == "420jpeg");
  auto buf = std::make_unique<StaticFrameBuffer<640, 360>>();
  int n = 0;
  CameraStatus s;
  double mean_first = 0;
  while ((s = cam.grab(*buf, 0)) == CameraStatus::kOk) {
    if (n == 0) {
      long sum = 0;
      for (int i = 0; i < 640 * 360; ++i) sum += buf->view().y[i];
      mean_first = static_cast<double>(sum) / (640 * 360);
    }
    ++n;
  }
  REQUIRE(s == CameraStatus::kEndOfStream);
  REQUIRE(n == 120);
  REQUIRE(buf->view().t_ns == 119 * 100'000'000LL);
  REQUIRE(mean_first > 16);  // a real picture, not zeros
  REQUIRE(mean_first < 235);
}

TEST_CASE("Y4M: absurd frame rates, a file without frames and oversized frames are refused at open", "[y4m]") {
  for (const char* f : {"F1:1000000000", "F1000000000:1", "F1001:1", "F1:11"}) {
    const std::string text = std::string("YUV4MPEG2 W4 H4 ") + f + "\n";
    const Bytes data = make_y4m(std::string("YUV4MPEG2 W4 H4 ") + f, 4, 4, 1, false);
    Y4mCamera cam;
    INFO(f);
    REQUIRE(cam.open_memory(data.data(), data.size()) == CameraStatus::kError);
    REQUIRE(std::string(cam.last_error()).find("frame rate") != std::string::npos);
  }
  for (const char* f : {"F1000:1", "F1:10", "F30000:1001"}) {
    const Bytes data = make_y4m(std::string("YUV4MPEG2 W4 H4 ") + f, 4, 4, 1, false);
    Y4mCamera cam;
    INFO(f);
    REQUIRE(cam.open_memory(data.data(), data.size()) == CameraStatus::kOk);
  }
  const Bytes empty = make_y4m("YUV4MPEG2 W4 H4 F25:1", 4, 4, 0, false);
  Y4mCamera cam;
  REQUIRE(cam.open_memory(empty.data(), empty.size()) == CameraStatus::kError);
  REQUIRE(std::string(cam.last_error()).find("no frame") != std::string::npos);
  // A 16384 x 16384 header is refused by a camera limited to 640 x 480 before a byte of it is
  // read (the file is only the header line and a FRAME marker: nothing sized from it).
  const std::string huge = "YUV4MPEG2 W16384 H16384 F30:1\nFRAME\n";
  Y4mCamera small;
  small.set_max_size(640, 480);
  REQUIRE(small.open_memory(reinterpret_cast<const std::uint8_t*>(huge.data()), huge.size()) == CameraStatus::kError);
  REQUIRE(std::string(small.last_error()).find("16384x16384 frames exceed the 640x480") != std::string::npos);
}

TEST_CASE("Y4M paced by a clock: a 10 fps clip lasts 2 s, late frames are dropped", "[y4m][pace]") {
  const Bytes data = make_y4m("YUV4MPEG2 W8 H8 F10:1", 8, 8, 20, false);
  kestrel::rt::VirtualClock clock{5'000'000'000};
  Y4mCamera cam;
  REQUIRE(cam.open_memory(data.data(), data.size(), clock.now_ns(), &clock) == CameraStatus::kOk);
  auto buf = std::make_unique<StaticFrameBuffer<8, 8, true>>();
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
  REQUIRE(buf->view().frame_counter == 0);
  REQUIRE(frame_matches(buf->view(), 0, true));
  // Polled at the vision rate (every 33 ms) for 3 s: frames come at 10 Hz, the last at 1.9 s.
  int got = 1;
  std::int64_t last_t = 0, end_t = -1;
  for (int i = 1; i <= 90; ++i) {
    clock.advance_ns(33'333'333);
    const CameraStatus s = cam.grab(*buf, 0);
    if (s == CameraStatus::kOk) {
      ++got;
      last_t = clock.now_ns() - 5'000'000'000;
      REQUIRE(buf->view().t_ns <= clock.now_ns());  // never delivered before its time
      REQUIRE(frame_matches(buf->view(), static_cast<int>(buf->view().frame_counter), true));
    } else if (s == CameraStatus::kEndOfStream && end_t < 0) {
      end_t = clock.now_ns() - 5'000'000'000;
    } else {
      REQUIRE((s == CameraStatus::kNoFrame || s == CameraStatus::kEndOfStream));
    }
  }
  REQUIRE(got == 20);
  REQUIRE(last_t >= 1'900'000'000);
  REQUIRE(last_t < 2'000'000'000);
  REQUIRE(end_t >= 1'900'000'000);
  // Late: a grab 0.55 s after the last one skips to the newest due frame.
  Y4mCamera late;
  REQUIRE(late.open_memory(data.data(), data.size(), clock.now_ns(), &clock) == CameraStatus::kOk);
  REQUIRE(late.grab(*buf, 0) == CameraStatus::kOk);
  clock.advance_ns(550'000'000);
  REQUIRE(late.grab(*buf, 0) == CameraStatus::kOk);
  REQUIRE(buf->view().frame_counter == 5);
  REQUIRE(frame_matches(buf->view(), 5, true));
  REQUIRE(late.grab(*buf, 0) == CameraStatus::kNoFrame);
}
