// V4L2 camera (Linux): mmap streaming capture from /dev/videoN, GREY, YUYV or NV12 delivered
// as an 8-bit Y plane (plus I420/NV12 chroma when the caller's FrameBuffer wants colour).
// grab() drains every completed buffer (non-blocking VIDIOC_DQBUF), keeps the newest, re-queues
// the older ones at once (so a slow consumer never sees stale frames), copies it out and
// re-queues it. Timestamps: the driver's (CLOCK_MONOTONIC when it says so), else the Clock at
// dequeue. All kernel access goes through V4l2Ops, a function table, so tests run against a
// fake device. Capacity: kMaxBuffers mmap buffers. No heap (the kernel buffers are mapped).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include <poll.h>
#include <sys/types.h>

#include "hal/interfaces/camera.h"
#include "rtos_shim/clock/clock.h"

namespace kestrel::hal::linux_hal {

// The seam: every syscall the driver makes. ctx is passed back untouched.
struct V4l2Ops {
  void* ctx = nullptr;
  int (*open)(void* ctx, const char* path, int flags) = nullptr;
  int (*close)(void* ctx, int fd) = nullptr;
  int (*ioctl)(void* ctx, int fd, unsigned long request, void* arg) = nullptr;
  void* (*mmap)(void* ctx, std::size_t length, int fd, off_t offset) = nullptr;
  int (*munmap)(void* ctx, void* addr, std::size_t length) = nullptr;
  int (*poll)(void* ctx, int fd, int timeout_ms) = nullptr;  // >0 readable, 0 timeout, <0 error
};
V4l2Ops system_v4l2_ops();

enum class V4l2Format : std::uint8_t { kAuto, kGrey, kYuyv, kNv12 };

struct V4l2Config {
  const char* device = "/dev/video0";
  std::int32_t width = 640;
  std::int32_t height = 480;
  float fps = 30;
  V4l2Format format = V4l2Format::kAuto;  // kAuto: GREY, then NV12, then YUYV
  std::uint32_t buffers = 4;
};

class V4l2Camera final : public Camera {
 public:
  static constexpr std::size_t kMaxBuffers = 8;

  V4l2Camera(const rt::Clock& clock, V4l2Ops ops = system_v4l2_ops());
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  // Opens, negotiates format/size/rate, maps buffers and starts streaming.
  CameraStatus start(const V4l2Config& cfg);
  void stop();
  bool streaming() const { return streaming_; }
  V4l2Format format() const { return format_; }
  std::int32_t bytes_per_line() const { return bytesperline_; }
  std::uint32_t frames_dropped() const { return dropped_; }  // newer frame replaced it
  std::uint32_t frames_corrupt() const { return corrupt_; }  // V4L2_BUF_FLAG_ERROR / short

  CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) override;
  CameraInfo info() const override { return info_; }
  const char* last_error() const override { return error_; }

 private:
  CameraStatus fail(const char* msg);
  bool try_format(std::uint32_t fourcc);
  bool convert(std::uint32_t index, std::uint32_t bytesused, FrameBuffer& out);
  int xioctl(unsigned long req, void* arg);
  void requeue(std::uint32_t index);

  const rt::Clock& clock_;
  V4l2Ops ops_;
  int fd_ = -1;
  bool streaming_ = false;
  struct Mapped {
    void* start = nullptr;
    std::size_t length = 0;
  };
  std::array<Mapped, kMaxBuffers> bufs_{};
  std::uint32_t nbufs_ = 0;
  V4l2Format format_ = V4l2Format::kAuto;
  std::int32_t bytesperline_ = 0;
  std::uint32_t sizeimage_ = 0;
  CameraInfo info_{};
  std::uint32_t dropped_ = 0;
  std::uint32_t corrupt_ = 0;
  const char* error_ = "";
};

}  // namespace kestrel::hal::linux_hal
