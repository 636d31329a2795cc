// V4L2 camera against a fake kernel (the V4l2Ops seam): format negotiation and fallback,
// driver-adjusted size and stride, GREY/YUYV/NV12 -> Y plane (+ chroma), newest-frame policy
// with re-queueing, timeouts, error buffers, teardown, allocation-free grab.
#include <catch2/catch.hpp>

#include <cerrno>
#include <linux/videodev2.h>
#include <memory>
#include <vector>

#include "hal/linux/v4l2_camera.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;
using namespace kestrel::hal;
using namespace kestrel::hal::linux_hal;

namespace {

struct FakeV4l2 {
  // device description
  std::vector<std::uint32_t> formats = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12};
  std::uint32_t max_w = 640, max_h = 480, pad = 16;  // bytesperline = w * bpp + pad
  std::uint32_t caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  bool monotonic = true;
  // state
  std::uint32_t fmt = 0, w = 0, h = 0, bpl = 0, size = 0;
  struct Buf {
    std::vector<std::uint8_t> mem;
    bool queued = false, filled = false, error = false;
    std::uint32_t seq = 0;
    std::int64_t t_us = 0;
  };
  std::vector<Buf> bufs;
  std::vector<std::uint32_t> fill_order;
  bool streaming = false, open = false;
  int munmaps = 0;
  std::uint32_t next_seq = 0;
  std::uint32_t fps_num = 1, fps_den = 30;

  std::uint8_t pattern(std::uint32_t seq, std::uint32_t r, std::uint32_t c) const {
    return static_cast<std::uint8_t>(r * 7 + c * 3 + seq * 11);
  }
  std::size_t queued() const {
    std::size_t n = 0;
    for (const Buf& b : bufs) n += b.queued ? 1 : 0;
    return n;
  }
  // Completes up to k queued buffers with a frame each.
  void produce(int k, bool error = false) {
    for (std::uint32_t i = 0; i < bufs.size() && k > 0; ++i) {
      Buf& b = bufs[i];
      if (!b.queued || b.filled) continue;
      b.filled = true;
      b.error = error;
      b.seq = next_seq++;
      b.t_us = 1'000'000 + 33'333 * static_cast<std::int64_t>(b.seq);
      for (std::uint32_t r = 0; r < h; ++r) {
        for (std::uint32_t c = 0; c < w; ++c) {
          const std::uint8_t y = pattern(b.seq, r, c);
          if (fmt == V4L2_PIX_FMT_YUYV) {
            b.mem[r * bpl + 2 * c] = y;
            b.mem[r * bpl + 2 * c + 1] = static_cast<std::uint8_t>((c % 2 == 0 ? 100 : 200) + r);  // U / V
          } else {
            b.mem[r * bpl + c] = y;
          }
        }
      }
      if (fmt == V4L2_PIX_FMT_NV12) {
        for (std::uint32_t r = 0; r < (h + 1) / 2; ++r) {
          for (std::uint32_t c = 0; c < w; ++c) b.mem[(h + r) * bpl + c] = static_cast<std::uint8_t>(c + 5 * r);
        }
      }
      fill_order.push_back(i);
      --k;
    }
  }

  static FakeV4l2& self(void* ctx) { return *static_cast<FakeV4l2*>(ctx); }
  static int s_open(void* ctx, const char*, int) {
    self(ctx).open = true;
    return 7;
  }
  static int s_close(void* ctx, int) {
    self(ctx).open = false;
    return 0;
  }
  static void* s_mmap(void* ctx, std::size_t len, int, off_t off) {
    FakeV4l2& f = self(ctx);
    const std::size_t i = static_cast<std::size_t>(off) / 0x100000;
    if (i >= f.bufs.size() || len != f.bufs[i].mem.size()) return nullptr;
    return f.bufs[i].mem.data();
  }
  static int s_munmap(void* ctx, void*, std::size_t) {
    ++self(ctx).munmaps;
    return 0;
  }
  static int s_poll(void* ctx, int, int) {
    for (const Buf& b : self(ctx).bufs) {
      if (b.filled) return 1;
    }
    return 0;
  }
  static int fail(int e) {
    errno = e;
    return -1;
  }
  static int s_ioctl(void* ctx, int, unsigned long req, void* arg) {
    FakeV4l2& f = self(ctx);
    switch (req) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        c->capabilities = f.caps | V4L2_CAP_DEVICE_CAPS;
        c->device_caps = f.caps;
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* fm = static_cast<v4l2_format*>(arg);
        bool known = false;
        for (auto x : f.formats) known |= x == fm->fmt.pix.pixelformat;
        if (!known) fm->fmt.pix.pixelformat = f.formats.empty() ? 0 : f.formats[0];  // like drivers: substitute
        f.fmt = fm->fmt.pix.pixelformat;
        f.w = fm->fmt.pix.width > f.max_w ? f.max_w : fm->fmt.pix.width;
        f.h = fm->fmt.pix.height > f.max_h ? f.max_h : fm->fmt.pix.height;
        const std::uint32_t bpp = f.fmt == V4L2_PIX_FMT_YUYV ? 2 : 1;
        f.bpl = f.w * bpp + f.pad;
        f.size = f.bpl * f.h * (f.fmt == V4L2_PIX_FMT_NV12 ? 3 : 2) / 2;
        if (f.fmt == V4L2_PIX_FMT_GREY || f.fmt == V4L2_PIX_FMT_YUYV) f.size = f.bpl * f.h;
        fm->fmt.pix.width = f.w;
        fm->fmt.pix.height = f.h;
        fm->fmt.pix.bytesperline = f.bpl;
        fm->fmt.pix.sizeimage = f.size;
        return 0;
      }
      case VIDIOC_G_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe = {f.fps_num, f.fps_den};
        return 0;
      }
      case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        // device only does 15 or 30 fps: round down
        const double want = static_cast<double>(p->parm.capture.timeperframe.denominator) /
                            p->parm.capture.timeperframe.numerator;
        f.fps_den = want >= 30 ? 30 : 15;
        p->parm.capture.timeperframe = {1, f.fps_den};
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
        f.bufs.assign(r->count, Buf{});
        for (Buf& b : f.bufs) b.mem.assign(f.size, 0);
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= f.bufs.size()) return fail(EINVAL);
        b->length = static_cast<std::uint32_t>(f.bufs[b->index].mem.size());
        b->m.offset = b->index * 0x100000;
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= f.bufs.size() || f.bufs[b->index].queued) return fail(EINVAL);
        f.bufs[b->index].queued = true;
        f.bufs[b->index].filled = false;
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (!f.streaming) return fail(EINVAL);
        for (std::size_t k = 0; k < f.fill_order.size(); ++k) {
          const std::uint32_t i = f.fill_order[k];
          Buf& x = f.bufs[i];
          if (!x.queued || !x.filled) continue;
          f.fill_order.erase(f.fill_order.begin() + static_cast<long>(k));
          x.queued = false;
          b->index = i;
          b->bytesused = f.size;
          b->sequence = x.seq;
          b->flags = (f.monotonic ? V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC : 0) | (x.error ? V4L2_BUF_FLAG_ERROR : 0);
          b->timestamp.tv_sec = x.t_us / 1'000'000;
          b->timestamp.tv_usec = x.t_us % 1'000'000;
          return 0;
        }
        return fail(EAGAIN);
      }
      case VIDIOC_STREAMON: f.streaming = true; return 0;
      case VIDIOC_STREAMOFF: f.streaming = false; return 0;
      default: return fail(ENOTTY);
    }
  }
  V4l2Ops ops() {
    V4l2Ops o;
    o.ctx = this;
    o.open = s_open;
    o.close = s_close;
    o.ioctl = s_ioctl;
    o.mmap = s_mmap;
    o.munmap = s_munmap;
    o.poll = s_poll;
    return o;
  }
};

V4l2Config config(std::int32_t w, std::int32_t h, V4l2Format f = V4l2Format::kAuto) {
  V4l2Config c;
  c.width = w;
  c.height = h;
  c.format = f;
  c.fps = 30;
  return c;
}

}  // namespace

TEST_CASE("V4L2 GREY capture: pixels, stride, timestamp, counter", "[v4l2]") {
  FakeV4l2 dev;
  rt::VirtualClock clock(0);
  V4l2Camera cam(clock, dev.ops());
  REQUIRE(cam.start(config(64, 48)) == CameraStatus::kOk);
  REQUIRE(cam.format() == V4l2Format::kGrey);
  REQUIRE(cam.bytes_per_line() == 64 + 16);
  REQUIRE(cam.info().fps == Approx(30));
  REQUIRE(dev.queued() == 4);
  auto buf = std::make_unique<StaticFrameBuffer<64, 48>>();
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kNoFrame);
  REQUIRE(cam.grab(*buf, 5 * rt::kNsPerMs) == CameraStatus::kTimeout);
  dev.produce(1);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
  const FrameView& v = buf->view();
  REQUIRE(v.width == 64);
  REQUIRE(v.height == 48);
  REQUIRE(v.stride == 64);
  bool same = true;
  for (int r = 0; r < 48; ++r) {
    for (int c = 0; c < 64; ++c) same &= v.at(c, r) == dev.pattern(0, static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(c));
  }
  REQUIRE(same);
  REQUIRE(v.frame_counter == 0);
  REQUIRE(v.t_ns == 1'000'000'000);
  REQUIRE(dev.queued() == 4);  // handed back
}

TEST_CASE("V4L2 grab returns the newest frame and re-queues the rest", "[v4l2]") {
  FakeV4l2 dev;
  rt::VirtualClock clock(0);
  V4l2Camera cam(clock, dev.ops());
  REQUIRE(cam.start(config(32, 24)) == CameraStatus::kOk);
  auto buf = std::make_unique<StaticFrameBuffer<32, 24>>();
  dev.produce(3);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
  REQUIRE(buf->view().frame_counter == 2);
  REQUIRE(buf->view().at(5, 7) == dev.pattern(2, 7, 5));
  REQUIRE(cam.frames_dropped() == 2);
  REQUIRE(dev.queued() == 4);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kNoFrame);
  // An error-flagged buffer is skipped.
  dev.produce(1, true);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kNoFrame);
  REQUIRE(cam.frames_corrupt() == 1);
  dev.produce(1);
  REQUIRE_NO_ALLOC(REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk));
  REQUIRE(buf->view().frame_counter == 4);
  // Buffer too small for the negotiated size.
  auto tiny = std::make_unique<StaticFrameBuffer<16, 16>>();
  dev.produce(1);
  REQUIRE(cam.grab(*tiny, 0) == CameraStatus::kBufferTooSmall);
  cam.stop();
  REQUIRE(dev.munmaps == 4);
  REQUIRE_FALSE(dev.open);
  REQUIRE(cam.grab(*buf, 0) == CameraStatus::kNotStarted);
}

TEST_CASE("V4L2 YUYV and NV12 give the Y plane and chroma", "[v4l2]") {
  rt::VirtualClock clock(0);
  {
    FakeV4l2 dev;
    dev.formats = {V4L2_PIX_FMT_YUYV};
    V4l2Camera cam(clock, dev.ops());
    REQUIRE(cam.start(config(20, 10)) == CameraStatus::kOk);  // kAuto falls back to YUYV
    REQUIRE(cam.format() == V4l2Format::kYuyv);
    auto buf = std::make_unique<StaticFrameBuffer<20, 10, true>>();
    dev.produce(1);
    REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
    const FrameView& v = buf->view();
    REQUIRE(v.chroma == ChromaLayout::kI420);
    bool same = true;
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 20; ++c) same &= v.at(c, r) == dev.pattern(0, static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(c));
    }
    REQUIRE(same);
    REQUIRE(v.u[3 * v.chroma_stride + 2] == 100 + 6);  // U of row 6
    REQUIRE(v.v[3 * v.chroma_stride + 2] == 200 + 6);
  }
  {
    FakeV4l2 dev;
    V4l2Camera cam(clock, dev.ops());
    REQUIRE(cam.start(config(20, 10, V4l2Format::kNv12)) == CameraStatus::kOk);
    auto buf = std::make_unique<StaticFrameBuffer<20, 10, true>>();
    dev.produce(1);
    REQUIRE(cam.grab(*buf, 0) == CameraStatus::kOk);
    const FrameView& v = buf->view();
    REQUIRE(v.chroma == ChromaLayout::kNv12);
    REQUIRE(v.at(19, 9) == dev.pattern(0, 9, 19));
    REQUIRE(v.u[2 * v.chroma_stride + 7] == 7 + 10);
  }
}

TEST_CASE("V4L2 negotiation: size clamp, rate, unsupported devices", "[v4l2]") {
  rt::VirtualClock clock(0);
  {
    FakeV4l2 dev;
    V4l2Camera cam(clock, dev.ops());
    V4l2Config c = config(1920, 1080);
    c.fps = 20;
    REQUIRE(cam.start(c) == CameraStatus::kOk);
    REQUIRE(cam.info().width == 640);
    REQUIRE(cam.info().height == 480);
    REQUIRE(cam.info().fps == Approx(15));  // the device rounded 20 down
  }
  {
    FakeV4l2 dev;
    dev.formats = {V4L2_PIX_FMT_MJPEG};
    V4l2Camera cam(clock, dev.ops());
    REQUIRE(cam.start(config(64, 48)) == CameraStatus::kError);
    REQUIRE(std::string(cam.last_error()).find("pixel format") != std::string::npos);
    REQUIRE_FALSE(dev.open);
  }
  {
    FakeV4l2 dev;
    dev.caps = V4L2_CAP_VIDEO_CAPTURE;  // read() only
    V4l2Camera cam(clock, dev.ops());
    REQUIRE(cam.start(config(64, 48)) == CameraStatus::kError);
    REQUIRE(std::string(cam.last_error()).find("streaming") != std::string::npos);
  }
  {
    FakeV4l2 dev;
    V4l2Camera cam(clock, dev.ops());
    V4l2Config c = config(64, 48);
    c.buffers = 1;
    REQUIRE(cam.start(c) == CameraStatus::kError);
  }
}
