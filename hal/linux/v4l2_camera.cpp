#include "hal/linux/v4l2_camera.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace kestrel::hal::linux_hal {
namespace {

int sys_open(void*, const char* path, int flags) { return ::open(path, flags); }
int sys_close(void*, int fd) { return ::close(fd); }
int sys_ioctl(void*, int fd, unsigned long req, void* arg) { return ::ioctl(fd, req, arg); }
void* sys_mmap(void*, std::size_t len, int fd, off_t off) {
  void* p = ::mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_SHARED, fd, off);
  return p == MAP_FAILED ? nullptr : p;
}
int sys_munmap(void*, void* addr, std::size_t len) { return ::munmap(addr, len); }
int sys_poll(void*, int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms);
}

}  // namespace

V4l2Ops system_v4l2_ops() {
  V4l2Ops o;
  o.open = sys_open;
  o.close = sys_close;
  o.ioctl = sys_ioctl;
  o.mmap = sys_mmap;
  o.munmap = sys_munmap;
  o.poll = sys_poll;
  return o;
}

V4l2Camera::V4l2Camera(const rt::Clock& clock, V4l2Ops ops) : clock_(clock), ops_(ops) {}

V4l2Camera::~V4l2Camera() { stop(); }

int V4l2Camera::xioctl(unsigned long req, void* arg) {
  int r;
  do {
    r = ops_.ioctl(ops_.ctx, fd_, req, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

CameraStatus V4l2Camera::fail(const char* msg) {
  error_ = msg;
  stop();
  return CameraStatus::kError;
}

bool V4l2Camera::try_format(std::uint32_t fourcc) {
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = static_cast<std::uint32_t>(info_.width);
  f.fmt.pix.height = static_cast<std::uint32_t>(info_.height);
  f.fmt.pix.pixelformat = fourcc;
  f.fmt.pix.field = V4L2_FIELD_ANY;
  if (xioctl(VIDIOC_S_FMT, &f) < 0 || f.fmt.pix.pixelformat != fourcc) return false;
  info_.width = static_cast<std::int32_t>(f.fmt.pix.width);
  info_.height = static_cast<std::int32_t>(f.fmt.pix.height);
  const std::uint32_t min_bpl = fourcc == V4L2_PIX_FMT_YUYV ? 2 * f.fmt.pix.width : f.fmt.pix.width;
  bytesperline_ = static_cast<std::int32_t>(f.fmt.pix.bytesperline >= min_bpl ? f.fmt.pix.bytesperline : min_bpl);
  sizeimage_ = f.fmt.pix.sizeimage;
  return info_.width > 0 && info_.height > 0;
}

CameraStatus V4l2Camera::start(const V4l2Config& cfg) {
  stop();
  error_ = "";
  if (cfg.width <= 0 || cfg.height <= 0 || cfg.buffers < 2 || cfg.buffers > kMaxBuffers) {
    error_ = "bad config: size must be positive, buffers 2..8";
    return CameraStatus::kError;
  }
  fd_ = ops_.open(ops_.ctx, cfg.device, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    error_ = "cannot open the video device";
    return CameraStatus::kError;
  }
  v4l2_capability cap{};
  if (xioctl(VIDIOC_QUERYCAP, &cap) < 0) return fail("VIDIOC_QUERYCAP failed: not a V4L2 device");
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) return fail("device cannot capture video");
  if (!(caps & V4L2_CAP_STREAMING)) return fail("device does not support streaming I/O");

  info_ = CameraInfo{};
  info_.width = cfg.width;
  info_.height = cfg.height;
  struct Cand {
    V4l2Format f;
    std::uint32_t cc;
  };
  const Cand all[3] = {{V4l2Format::kGrey, V4L2_PIX_FMT_GREY},
                       {V4l2Format::kNv12, V4L2_PIX_FMT_NV12},
                       {V4l2Format::kYuyv, V4L2_PIX_FMT_YUYV}};
  bool ok = false;
  for (const Cand& c : all) {
    if (cfg.format != V4l2Format::kAuto && cfg.format != c.f) continue;
    if (try_format(c.cc)) {
      format_ = c.f;
      ok = true;
      break;
    }
  }
  if (!ok) return fail("no supported pixel format (GREY, NV12, YUYV) at this size");
  info_.chroma = format_ == V4l2Format::kGrey ? ChromaLayout::kNone
                 : format_ == V4l2Format::kNv12 ? ChromaLayout::kNv12
                                                : ChromaLayout::kI420;

  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  info_.fps = cfg.fps;
  if (cfg.fps > 0 && xioctl(VIDIOC_G_PARM, &parm) == 0 &&
      (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(cfg.fps * 1000.0f + 0.5f);
    if (xioctl(VIDIOC_S_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0) {
      info_.fps = static_cast<float>(parm.parm.capture.timeperframe.denominator) /
                  static_cast<float>(parm.parm.capture.timeperframe.numerator);
    }
  }

  v4l2_requestbuffers req{};
  req.count = cfg.buffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(VIDIOC_REQBUFS, &req) < 0) return fail("VIDIOC_REQBUFS failed (mmap streaming)");
  if (req.count < 2) return fail("driver granted fewer than 2 buffers");
  nbufs_ = req.count > kMaxBuffers ? static_cast<std::uint32_t>(kMaxBuffers) : req.count;
  for (std::uint32_t i = 0; i < nbufs_; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(VIDIOC_QUERYBUF, &b) < 0) return fail("VIDIOC_QUERYBUF failed");
    void* p = ops_.mmap(ops_.ctx, b.length, fd_, static_cast<off_t>(b.m.offset));
    if (p == nullptr) return fail("mmap of a capture buffer failed");
    bufs_[i] = Mapped{p, b.length};
    if (xioctl(VIDIOC_QBUF, &b) < 0) return fail("VIDIOC_QBUF failed");
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(VIDIOC_STREAMON, &type) < 0) return fail("VIDIOC_STREAMON failed");
  streaming_ = true;
  return CameraStatus::kOk;
}

void V4l2Camera::stop() {
  if (fd_ < 0) return;
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)xioctl(VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  for (std::uint32_t i = 0; i < kMaxBuffers; ++i) {
    if (bufs_[i].start != nullptr) (void)ops_.munmap(ops_.ctx, bufs_[i].start, bufs_[i].length);
    bufs_[i] = Mapped{};
  }
  nbufs_ = 0;
  (void)ops_.close(ops_.ctx, fd_);
  fd_ = -1;
}

void V4l2Camera::requeue(std::uint32_t index) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  (void)xioctl(VIDIOC_QBUF, &b);
}

bool V4l2Camera::convert(std::uint32_t index, std::uint32_t bytesused, FrameBuffer& out) {
  const std::int32_t w = info_.width, h = info_.height, bpl = bytesperline_;
  const auto* src = static_cast<const std::uint8_t*>(bufs_[index].start);
  std::size_t need = static_cast<std::size_t>(bpl) * static_cast<std::size_t>(h);
  if (format_ == V4l2Format::kNv12) need += static_cast<std::size_t>(bpl) * static_cast<std::size_t>((h + 1) / 2);
  if (need > bufs_[index].length || (bytesused != 0 && bytesused < need)) return false;
  if (!out.layout(w, h, info_.chroma)) return false;
  std::uint8_t* y = out.y_mut();
  const FrameView& v = out.view();
  const std::size_t sw = static_cast<std::size_t>(w);
  if (format_ == V4l2Format::kYuyv) {
    for (std::int32_t r = 0; r < h; ++r) {
      const std::uint8_t* s = src + static_cast<std::size_t>(r) * static_cast<std::size_t>(bpl);
      std::uint8_t* d = y + static_cast<std::size_t>(r) * sw;
      for (std::size_t c = 0; c < sw; ++c) d[c] = s[2 * c];
    }
    if (v.chroma == ChromaLayout::kI420) {  // 4:2:2 -> 4:2:0: chroma of the even rows
      std::uint8_t* u = out.u_mut();
      std::uint8_t* vv = out.v_mut();
      const std::size_t cw = static_cast<std::size_t>(v.chroma_stride);
      for (std::int32_t r = 0; r < (h + 1) / 2; ++r) {
        const std::uint8_t* s = src + static_cast<std::size_t>(2 * r) * static_cast<std::size_t>(bpl);
        for (std::size_t c = 0; c < cw; ++c) {
          u[static_cast<std::size_t>(r) * cw + c] = s[4 * c + 1];
          vv[static_cast<std::size_t>(r) * cw + c] = (4 * c + 3 < 2 * sw) ? s[4 * c + 3] : 128;
        }
      }
    }
    return true;
  }
  for (std::int32_t r = 0; r < h; ++r) {
    std::memcpy(y + static_cast<std::size_t>(r) * sw, src + static_cast<std::size_t>(r) * static_cast<std::size_t>(bpl), sw);
  }
  if (format_ == V4l2Format::kNv12 && v.chroma == ChromaLayout::kNv12) {
    const std::uint8_t* uv = src + static_cast<std::size_t>(bpl) * static_cast<std::size_t>(h);
    std::uint8_t* d = out.u_mut();
    const std::size_t cs = static_cast<std::size_t>(v.chroma_stride);
    for (std::int32_t r = 0; r < (h + 1) / 2; ++r) {
      std::memcpy(d + static_cast<std::size_t>(r) * cs, uv + static_cast<std::size_t>(r) * static_cast<std::size_t>(bpl), cs);
    }
  }
  return true;
}

CameraStatus V4l2Camera::grab(FrameBuffer& out, std::int64_t timeout_ns) {
  if (!streaming_) return CameraStatus::kNotStarted;
  if (!out.fits(info_.width, info_.height, info_.chroma)) return CameraStatus::kBufferTooSmall;
  const std::int64_t deadline = clock_.now_ns() + (timeout_ns > 0 ? timeout_ns : 0);
  bool have = false;
  v4l2_buffer newest{};
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(VIDIOC_DQBUF, &b) == 0) {
      if (b.index >= nbufs_) continue;
      if (b.flags & V4L2_BUF_FLAG_ERROR) {
        ++corrupt_;
        requeue(b.index);
        continue;
      }
      if (have) {
        ++dropped_;
        requeue(newest.index);
      }
      newest = b;
      have = true;
      continue;
    }
    if (errno != EAGAIN) {
      if (have) requeue(newest.index);
      error_ = "VIDIOC_DQBUF failed";
      return CameraStatus::kError;
    }
    if (have) break;
    const std::int64_t left = deadline - clock_.now_ns();
    if (timeout_ns <= 0) return CameraStatus::kNoFrame;
    if (left <= 0) return CameraStatus::kTimeout;
    const int ms = static_cast<int>((left + rt::kNsPerMs - 1) / rt::kNsPerMs);
    const int pr = ops_.poll(ops_.ctx, fd_, ms);
    if (pr < 0 && errno != EINTR) {
      error_ = "poll on the video device failed";
      return CameraStatus::kError;
    }
    if (pr == 0) return CameraStatus::kTimeout;
  }
  const bool ok = convert(newest.index, newest.bytesused, out);
  std::int64_t t_ns = clock_.now_ns();
  if ((newest.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    t_ns = static_cast<std::int64_t>(newest.timestamp.tv_sec) * rt::kNsPerS +
           static_cast<std::int64_t>(newest.timestamp.tv_usec) * rt::kNsPerUs;
  }
  requeue(newest.index);
  if (!ok) {
    ++corrupt_;
    return CameraStatus::kNoFrame;
  }
  out.stamp(t_ns, newest.sequence);
  return CameraStatus::kOk;
}

}  // namespace kestrel::hal::linux_hal
