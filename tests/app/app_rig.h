// A rig for the whole Application on in-memory HAL fakes (tests/replay, tests/app, kestrel-bench
// executive): a procedural camera (grey texture drifting across the frame, optionally with a
// textured target moving on its own), a byte pipe standing in for the UART, a PX4-like autopilot
// speaking real MAVLink, and a rangefinder fake. Nothing here allocates after construction.
#pragma once
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "app/core/application.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/tlog.h"

namespace kestrel::test {

// Grey texture drifting across the frame (one frame every 33 ms of the clock); with a target,
// a 48x48 patch of another texture moves on a slow ellipse over it.
class RigCamera final : public hal::Camera {
 public:
  RigCamera(const rt::Clock& clock, int w, int h, bool target, unsigned seed = 7)
      : clock_(clock), w_(w), h_(h), target_(target) {
    cv::setRNGSeed(static_cast<int>(seed));
    tex_.create(h + 64, w + 256, CV_8UC1);
    cv::randu(tex_, 0, 255);
    cv::GaussianBlur(tex_, tex_, cv::Size(5, 5), 1.5);
    patch_.create(48, 48, CV_8UC1);
    cv::randu(patch_, 0, 255);
    cv::GaussianBlur(patch_, patch_, cv::Size(3, 3), 1.0);
  }
  hal::CameraStatus grab(hal::FrameBuffer& out, std::int64_t) override {
    const std::int64_t now = clock_.now_ns();
    if (next_ns_ > now) return hal::CameraStatus::kNoFrame;
    if (!out.layout(w_, h_, hal::ChromaLayout::kNone)) return hal::CameraStatus::kBufferTooSmall;
    const int dx = static_cast<int>(seq_ % 200);
    for (int y = 0; y < h_; ++y)
      std::memcpy(out.y_mut() + y * w_, tex_.ptr<std::uint8_t>(y + 8) + dx, static_cast<std::size_t>(w_));
    if (target_) {
      const double a = 0.03 * static_cast<double>(seq_);
      const int cx = static_cast<int>(w_ * 0.5 + w_ * 0.18 * std::cos(a)) - 24;
      const int cy = static_cast<int>(h_ * 0.5 + h_ * 0.15 * std::sin(a)) - 24;
      for (int y = 0; y < 48; ++y) {
        const int yy = cy + y;
        if (yy < 0 || yy >= h_) continue;
        for (int x = 0; x < 48; ++x) {
          const int xx = cx + x;
          if (xx >= 0 && xx < w_) out.y_mut()[yy * w_ + xx] = patch_.at<std::uint8_t>(y, x);
        }
      }
    }
    out.stamp(now, seq_++);
    next_ns_ = now + 33'000'000;  // a hair faster than the 30 Hz vision task: a frame every run
    return hal::CameraStatus::kOk;
  }
  hal::CameraInfo info() const override { return {w_, h_, 30.0f, hal::ChromaLayout::kNone}; }
  const char* last_error() const override { return "none"; }

 private:
  const rt::Clock& clock_;
  int w_, h_;
  bool target_;
  cv::Mat tex_, patch_;
  std::int64_t next_ns_ = 0;
  std::uint64_t seq_ = 0;
};

// Both ends of a byte pipe: Kestrel reads what the autopilot wrote and vice versa.
class MemoryLink final : public hal::FcuLink {
 public:
  std::vector<std::uint8_t> to_kestrel, from_kestrel;
  std::size_t rd = 0;
  MemoryLink() {
    to_kestrel.reserve(1 << 21);
    from_kestrel.reserve(1 << 22);
  }
  hal::LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override {
    n = std::min(cap, to_kestrel.size() - rd);
    std::memcpy(buf, to_kestrel.data() + rd, n);
    rd += n;
    return hal::LinkStatus::kOk;
  }
  hal::LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override {
    if (from_kestrel.size() + len > from_kestrel.capacity()) {  // never reallocate under the guard
      n = 0;
      return hal::LinkStatus::kWouldBlock;
    }
    from_kestrel.insert(from_kestrel.end(), buf, buf + len);
    n = len;
    return hal::LinkStatus::kOk;
  }
};

// A PX4-like autopilot: heartbeat 1 Hz, attitude (camera pitched down by the mount), distance
// and local position at 50 Hz.
struct RigAutopilot {
  MemoryLink& link;
  hal::mavlink::LinkEncoder enc{1, hal::mavlink::kMavCompIdAutopilot1};
  std::int64_t next_hb = 0, next_att = 0;
  bool send_attitude = true;  // false: attitude goes stale (failsafe tests)
  bool nan_attitude = false;  // true: the quaternion carries a NaN
  std::uint8_t buf[300] = {};
  template <typename M>
  void send(const M& m) {
    const std::size_t n = enc.encode(m, buf, sizeof buf);
    if (link.to_kestrel.size() + n <= link.to_kestrel.capacity())
      link.to_kestrel.insert(link.to_kestrel.end(), buf, buf + n);
  }
  void step(std::int64_t now) {
    namespace mav = hal::mavlink;
    const auto ms = static_cast<std::uint32_t>(now / 1'000'000);
    if (now >= next_hb) {
      mav::Heartbeat hb;
      hb.type = 2;
      hb.autopilot = mav::kMavAutopilotPx4;
      hb.base_mode = mav::kMavModeFlagCustomModeEnabled | mav::kMavModeFlagSafetyArmed;
      hb.custom_mode = 6u << 16;  // OFFBOARD
      hb.system_status = mav::kMavStateActive;
      send(hb);
      next_hb = now + 1'000'000'000;
    }
    if (now >= next_att) {
      if (send_attitude) {
        mav::AttitudeQuaternion q;
        q.time_boot_ms = ms;
        if (nan_attitude) q.q1 = std::nanf("");
        send(q);
      }
      mav::DistanceSensor d;
      d.time_boot_ms = ms;
      d.min_distance = 10;
      d.max_distance = 4000;
      d.current_distance = 1500;
      d.orientation = mav::kMavSensorRotationPitch270;
      send(d);
      mav::LocalPositionNed lp;
      lp.time_boot_ms = ms;
      lp.z = -15;
      send(lp);
      next_att = now + 20'000'000;
    }
  }
};

// A downward rangefinder on the board (20 Hz, 15 m).
class RigRangefinder final : public hal::Rangefinder {
 public:
  explicit RigRangefinder(const rt::Clock& c) : clk_(c) {}
  hal::SensorStatus latest(hal::RangeSample& s) const override {
    const std::int64_t k = clk_.now_ns() / 50'000'000;
    s = hal::RangeSample{};
    s.distance_m = 15.0f + 0.01f * static_cast<float>(k % 10);
    s.min_m = 0.1f;
    s.max_m = 40.0f;
    s.t_ns = k * 50'000'000;
    s.seq = static_cast<std::uint32_t>(k);
    s.valid = true;
    return hal::SensorStatus::kOk;
  }

 private:
  const rt::Clock& clk_;
};

struct AppRigOptions {
  int width = 640, height = 480;
  bool target = true;
  bool rangefinder = true;
  bool auto_engage = true;
  bool dry_run = false;
  std::string record_dir;  // non-empty: recorder enabled into this folder
  std::string params_file;  // gcs.params_file
  int max_file_mib = 64, max_files = 8, frame_decimation = 1;
  int flush_kib = 8192;
  int ring_mib = 32;
  bool sync = false;  // tmpfs/test speed; crash safety is tested in hal/flightlog
  rt::Clock* cost_clock = nullptr;
  int slow_writer_ms = 0;  // the recorder's writer sleeps this long after every chunk (a slow disk)
  bool tlog = false;       // FCU link .tlog (fcu.tlog), flushed by the recorder task into /dev/null
  std::function<void()> params_write;  // called on the parameter writer's thread before each write
  std::function<void(app::AppConfig&)> configure;  // last changes to the configuration
  bool gcs_link = false;   // a ground station's link (gcs.udp) as a second byte pipe (AppRig::gcs)
};

// The Application in virtual time on the fakes above: run_s() steps the autopilot and the
// executive one minor frame at a time.
struct AppRig {
  rt::VirtualClock clock{1'000'000'000};
  MemoryLink link;
  MemoryLink gcs;  // bound when AppRigOptions::gcs_link
  RigCamera camera;
  RigAutopilot ap{link};
  RigRangefinder range{clock};
  std::unique_ptr<app::Application> app;
  bool ok = false;
  std::string err;
  int slow_writer_ms = 0;
  std::function<void()> params_write;
  hal::mavlink::TlogWriter tlog;
  int tlog_fd = -1;
  ~AppRig() {
    app.reset();
    if (tlog_fd >= 0) ::close(tlog_fd);
  }

  explicit AppRig(const AppRigOptions& o) : camera(clock, o.width, o.height, o.target) {
    app::AppConfig cfg;
    cfg.fcu.dry_run = o.dry_run;
    cfg.camera.width = o.width;
    cfg.camera.height = o.height;
    cfg.auto_engage = o.auto_engage;
    cfg.gcs.params_file = o.params_file;
    if (!o.record_dir.empty()) {
      cfg.recorder.enabled = true;
      cfg.recorder.dir = o.record_dir;
      cfg.recorder.ring_mib = o.ring_mib;
      cfg.recorder.flush_kib = o.flush_kib;
      cfg.recorder.sync = o.sync;
      cfg.recorder.max_file_mib = o.max_file_mib;
      cfg.recorder.max_files = o.max_files;
      cfg.recorder.frame_decimation = o.frame_decimation;
    }
    if (o.configure) o.configure(cfg);
    app::apply_mount(cfg);
    app::AppHal h;
    h.camera = &camera;
    h.fcu_link = &link;
    h.clock = &clock;
    h.cost_clock = o.cost_clock;
    if (o.gcs_link) h.gcs_link = &gcs;
    if (o.rangefinder) h.rangefinder = &range;
    if (o.tlog) {
      tlog_fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
      h.tlog = &tlog;
      h.on_recorder = [](void* ctx) {
        auto& r = *static_cast<AppRig*>(ctx);
        if (r.tlog.size() > 0) (void)r.tlog.flush(r.tlog_fd);
      };
      h.hook_ctx = this;
    }
    slow_writer_ms = o.slow_writer_ms;
    if (slow_writer_ms > 0) {
      h.on_recorder_write = [](void* ctx) {
        std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<AppRig*>(ctx)->slow_writer_ms));
      };
      h.hook_ctx = this;
    }
    params_write = o.params_write;
    if (params_write) {
      h.on_params_write = [](void* ctx) { static_cast<AppRig*>(ctx)->params_write(); };
      h.hook_ctx = this;
    }
    app = std::make_unique<app::Application>(cfg, h);
    ok = app->init(err);
  }
  void run_s(double s) {
    const auto frames = static_cast<std::uint64_t>(s * 120);
    for (std::uint64_t i = 0; i < frames; ++i) {
      ap.step(clock.now_ns());
      (void)app->executive().run_minor_frame();
    }
  }
};

}  // namespace kestrel::test
