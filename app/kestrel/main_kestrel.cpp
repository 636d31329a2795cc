// kestrel: the onboard program. Reads one YAML config (camera, serial port, calibration, mount,
// gains, limits), opens the Linux HAL, and runs the Application's task table in real time until
// SIGINT/SIGTERM, then prints the per-task timing table.
//   kestrel --config kestrel.yaml [--dry-run] [--duration S] [--record DIR] [--check-config]
//   kestrel --print-config | --print-params   (the parameter tables as YAML / markdown)
// --dry-run sends telemetry (heartbeat, tracks, target status) but never a setpoint.
// --record DIR turns the flight recorder on (the config's recorder: section, into DIR); replay
// the log with `kestrel-replay --log DIR --out OUT`.
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "app/core/application.h"
#include "app/service/service_notifier.h"
#include "app/core/cli_args.h"
#include "hal/linux/serial_port.h"
#include "hal/linux/tfmini.h"
#include "hal/linux/udp_link.h"
#include "hal/linux/v4l2_camera.h"
#include "hal/mavlink/tlog.h"
#include "hal/mavlink/tlog_file.h"
#include "hal/replay/y4m_camera.h"
#include "rtos_shim/clock/clock.h"
#include "rtos_shim/realtime/realtime.h"

namespace {

// --check-config: the modules are initialised as at start-up, with no device opened.
class CheckCamera final : public kestrel::hal::Camera {
 public:
  kestrel::hal::CameraStatus grab(kestrel::hal::FrameBuffer&, std::int64_t) override {
    return kestrel::hal::CameraStatus::kNoFrame;
  }
  kestrel::hal::CameraInfo info() const override { return {}; }
  const char* last_error() const override { return "no camera (--check-config)"; }
};

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void usage() {
  std::printf(
      "usage: kestrel --config FILE [--dry-run] [--duration S] [--record DIR] [--check-config]\n"
      "  --config FILE    YAML configuration (see share/kestrel/kestrel.example.yaml)\n"
      "  --dry-run        send telemetry only, never a setpoint (overrides fcu.dry_run)\n"
      "  --duration S     stop after S seconds (default: until SIGINT/SIGTERM)\n"
      "  --record DIR     flight recorder on, log files in DIR (overrides recorder.enabled/dir)\n"
      "  --check-config   validate the configuration and the calibration, then exit\n"
      "  --print-config   print every key with its default, unit, range and meaning (the example YAML)\n"
      "  --print-params   print the key reference as markdown tables (README)\n");
}

struct Platform {
  kestrel::hal::mavlink::TlogWriter tlog;
  kestrel::hal::mavlink::TlogFile tlog_file;
  kestrel::hal::linux_hal::Tfmini* tfmini = nullptr;
  kestrel::app::ServiceNotifier service;  // systemd notify socket ($NOTIFY_SOCKET), else inert
};

void poll_hook(void* ctx) {
  auto* p = static_cast<Platform*>(ctx);
  if (p->tfmini) p->tfmini->poll();
}
void health_hook(void* ctx, const kestrel::app::HealthReport& r) { static_cast<Platform*>(ctx)->service.report(r); }
void recorder_hook(void* ctx) {
  auto* p = static_cast<Platform*>(ctx);
  if (p->tlog_file.is_open() && p->tlog.size() > 0) (void)p->tlog_file.flush(p->tlog);
}

// Why a serial port did not open: the OS error it recorded, or the status when there is none
// (an unsupported baud rate fails before any system call, errno is unrelated then).
const char* serial_error(kestrel::hal::linux_hal::SerialStatus s, const kestrel::hal::linux_hal::SerialPort& p) {
  if (s == kestrel::hal::linux_hal::SerialStatus::kBadBaud || p.last_errno() == 0) return kestrel::hal::linux_hal::to_string(s);
  return std::strerror(p.last_errno());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kestrel;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // one line at a time into the journal under systemd
  std::string config_path;
  bool dry_run = false, check_only = false;
  std::string record_dir;
  double duration_s = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc) {
      config_path = argv[++i];
    } else if (a == "--dry-run") {
      dry_run = true;
    } else if (a == "--check-config") {
      check_only = true;
    } else if (a == "--record" && i + 1 < argc) {
      record_dir = argv[++i];
    } else if (a == "--duration" && i + 1 < argc) {
      if (!app::parse_seconds(argv[++i], duration_s)) {
        std::fprintf(stderr, "kestrel: --duration '%s' is not a positive number of seconds\n", argv[i]);
        return 2;
      }
    } else if (a == "--print-config") {
      std::fputs(app::config_yaml().c_str(), stdout);
      return 0;
    } else if (a == "--print-params") {
      std::fputs(app::config_reference_markdown().c_str(), stdout);
      return 0;
    } else if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "kestrel: unknown argument '%s'\n", argv[i]);
      usage();
      return 2;
    }
  }
  if (config_path.empty()) {
    std::fprintf(stderr, "kestrel: --config FILE is required\n");
    usage();
    return 2;
  }
  app::AppConfig cfg;
  std::vector<std::string> errors;
  if (!app::load_app_config(config_path, cfg, errors)) {
    for (const auto& e : errors) std::fprintf(stderr, "kestrel: config %s\n", e.c_str());
    return 2;
  }
  if (dry_run) cfg.fcu.dry_run = true;
  if (!record_dir.empty()) {
    cfg.recorder.enabled = true;
    cfg.recorder.dir = record_dir;
  }
  algo::CameraIntrinsics k;
  std::string err;
  if (!app::resolve_intrinsics(cfg, k, err)) {
    std::fprintf(stderr, "kestrel: %s\n", err.c_str());
    return 2;
  }
  if (check_only) {
    // Everything start-up refuses, without opening a device or a log file.
    app::AppConfig probe = cfg;
    probe.recorder.enabled = false;
    static rt::PosixClock check_clock;
    static CheckCamera check_camera;
    app::AppHal check_hal;
    check_hal.camera = &check_camera;
    check_hal.clock = &check_clock;
    auto check_app = std::make_unique<app::Application>(probe, check_hal);
    if (!check_app->init(err)) {
      std::fprintf(stderr, "kestrel: config %s: start-up would refuse it: %s\n", config_path.c_str(), err.c_str());
      return 2;
    }
    std::printf("kestrel: %s is valid (camera %dx%d, fx %.1f, %s)\n", config_path.c_str(), k.width, k.height, k.fx,
                cfg.camera.calibration.empty() ? "pinhole from hfov_deg" : cfg.camera.calibration.c_str());
    return 0;
  }

  static rt::PosixClock clock;
  char why[256] = {};
  if (cfg.realtime.lock_memory && rt::lock_memory(why, sizeof why) != rt::Status::kOk)
    std::fprintf(stderr, "kestrel: warning: %s\n", why);
  if (cfg.realtime.cpu >= 0 && rt::set_cpu_affinity(cfg.realtime.cpu, why, sizeof why) != rt::Status::kOk)
    std::fprintf(stderr, "kestrel: warning: %s\n", why);
  if (cfg.realtime.fifo_priority > 0 &&
      rt::set_fifo_priority(cfg.realtime.fifo_priority, why, sizeof why) != rt::Status::kOk)
    std::fprintf(stderr, "kestrel: warning: %s (running without real-time priority)\n", why);

  // Camera.
  std::unique_ptr<hal::Camera> camera;
  if (cfg.camera.source == app::CameraSource::kV4l2) {
    auto v = std::make_unique<hal::linux_hal::V4l2Camera>(clock);
    hal::linux_hal::V4l2Config vc;
    vc.device = cfg.camera.device.c_str();
    vc.width = cfg.camera.width;
    vc.height = cfg.camera.height;
    vc.fps = static_cast<float>(cfg.camera.fps);
    vc.format = cfg.camera.pixel_format == "GREY"   ? hal::linux_hal::V4l2Format::kGrey
                : cfg.camera.pixel_format == "NV12" ? hal::linux_hal::V4l2Format::kNv12
                                                    : hal::linux_hal::V4l2Format::kYuyv;
    if (v->start(vc) != hal::CameraStatus::kOk) {
      std::fprintf(stderr, "kestrel: camera %s: %s\n", vc.device, v->last_error());
      return 1;
    }
    camera = std::move(v);
  } else {
    auto y = std::make_unique<hal::replay::Y4mCamera>();
    y->set_max_size(cfg.camera.width, cfg.camera.height);  // refuse a bigger file before anything is sized for it
    if (y->open(cfg.camera.device.c_str(), clock.now_ns(), &clock) != hal::CameraStatus::kOk) {  // paced by the clock
      std::fprintf(stderr, "kestrel: camera %s: %s\n", cfg.camera.device.c_str(), y->last_error());
      return 1;
    }
    camera = std::move(y);
  }

  // FCU UART.
  static hal::linux_hal::SerialPort fcu_port;
  if (const auto st = fcu_port.open(cfg.fcu.port.c_str(), static_cast<std::uint32_t>(cfg.fcu.baud));
      st != hal::linux_hal::SerialStatus::kOk) {
    std::fprintf(stderr, "kestrel: cannot open FCU serial port %s at %d baud: %s\n", cfg.fcu.port.c_str(),
                 cfg.fcu.baud, serial_error(st, fcu_port));
    return 1;
  }
  static Platform platform;
  app::AppHal h;
  h.camera = camera.get();
  h.fcu_link = &fcu_port;
  static hal::linux_hal::UdpLink gcs_udp;
  if (!cfg.gcs.udp.empty()) {
    if (const auto us = gcs_udp.open(cfg.gcs.udp.c_str()); us != hal::linux_hal::UdpStatus::kOk) {
      std::fprintf(stderr, "kestrel: gcs.udp %s: %s (%s)\n", cfg.gcs.udp.c_str(), hal::linux_hal::to_string(us),
                   std::strerror(gcs_udp.last_errno()));
      return 1;
    }
    h.gcs_link = &gcs_udp;
  }
  h.clock = &clock;
  h.hook_ctx = &platform;
  h.on_fcu_rx = &poll_hook;
  h.on_recorder = &recorder_hook;
  h.on_health = &health_hook;
  static hal::linux_hal::SerialPort range_port;
  std::unique_ptr<hal::linux_hal::Tfmini> tfmini;
  if (cfg.rangefinder.source == app::RangefinderSource::kTfmini) {
    if (const auto st = range_port.open(cfg.rangefinder.port.c_str(), static_cast<std::uint32_t>(cfg.rangefinder.baud));
        st != hal::linux_hal::SerialStatus::kOk) {
      std::fprintf(stderr, "kestrel: cannot open rangefinder port %s at %d baud: %s\n", cfg.rangefinder.port.c_str(),
                   cfg.rangefinder.baud, serial_error(st, range_port));
      return 1;
    }
    tfmini = std::make_unique<hal::linux_hal::Tfmini>(range_port, clock);
    platform.tfmini = tfmini.get();
    h.rangefinder = tfmini.get();
  }
  if (!cfg.fcu.tlog.empty()) {
    // Stamps in Unix-epoch microseconds (what QGroundControl / MAVProxy expect): the offset of
    // the realtime clock from the monotonic one the loop runs on, taken once at start.
    timespec rt_now{}, mono_now{};
    ::clock_gettime(CLOCK_REALTIME, &rt_now);
    ::clock_gettime(CLOCK_MONOTONIC, &mono_now);
    h.tlog_epoch_offset_us = (static_cast<std::int64_t>(rt_now.tv_sec) - mono_now.tv_sec) * 1000000 +
                             (static_cast<std::int64_t>(rt_now.tv_nsec) - mono_now.tv_nsec) / 1000;
    if (!platform.tlog_file.open(cfg.fcu.tlog.c_str(), rt_now.tv_sec,
                                 static_cast<std::uint64_t>(cfg.gcs.tlog_max_mib) << 20)) {
      std::fprintf(stderr, "kestrel: cannot create telemetry log for %s: %s\n", cfg.fcu.tlog.c_str(),
                   std::strerror(platform.tlog_file.errno_value()));
      return 1;
    }
    std::printf("kestrel: telemetry log %s\n", platform.tlog_file.path());
    h.tlog = &platform.tlog;
  }

  auto application = std::make_unique<app::Application>(cfg, h);
  if (!application->init(err)) {
    std::fprintf(stderr, "kestrel: %s\n", err.c_str());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("kestrel: running (%s), camera %s, FCU %s @ %d%s\n", config_path.c_str(), cfg.camera.device.c_str(),
              cfg.fcu.port.c_str(), cfg.fcu.baud, cfg.fcu.dry_run ? ", DRY RUN (no setpoints)" : "");
  if (cfg.recorder.enabled)
    std::printf("kestrel: recording to %s (every %d. frame%s)\n", cfg.recorder.dir.c_str(), cfg.recorder.frame_decimation,
                cfg.recorder.sync ? ", fdatasync per flush" : "");
  const auto ns = platform.service.open_from_env();
  if (ns != hal::linux_hal::NotifyStatus::kOk && ns != hal::linux_hal::NotifyStatus::kDisabled)
    std::fprintf(stderr, "kestrel: warning: NOTIFY_SOCKET: %s\n", hal::linux_hal::to_string(ns));
  platform.service.ready();
  rt::Executive& ex = application->executive();
  const std::int64_t end = duration_s > 0 ? clock.now_ns() + static_cast<std::int64_t>(duration_s * 1e9) : 0;
  while (!g_stop && (end == 0 || clock.now_ns() < end)) (void)ex.run_minor_frame();
  platform.service.stopping();
  recorder_hook(&platform);
  if (const app::AppRecorder* rec = application->recorder()) {
    const auto st = application->stop_recording();
    const auto rs = rec->stats();
    std::printf("flight log %s: %llu records written, %llu dropped (ring full), %llu frames stored of %llu, "
                "%llu files, %llu i/o errors%s%s\n",
                cfg.recorder.dir.c_str(), static_cast<unsigned long long>(rs.records_written),
                static_cast<unsigned long long>(rs.records_dropped), static_cast<unsigned long long>(rs.frames_stored),
                static_cast<unsigned long long>(rs.frames_seen), static_cast<unsigned long long>(rs.files_opened),
                static_cast<unsigned long long>(rs.io_errors), st == hal::flightlog::LogStatus::kOk ? "" : ": ",
                st == hal::flightlog::LogStatus::kOk ? "" : hal::flightlog::to_string(st));
  }
  ex.print_table(stdout);
  const auto& c = application->counters();
  std::printf("frames %llu, camera errors %llu, front-end rejects %llu, setpoints %llu (holds %llu), FCU losses %llu\n",
              static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.camera_errors),
              static_cast<unsigned long long>(c.frontend_rejects), static_cast<unsigned long long>(c.setpoints),
              static_cast<unsigned long long>(c.holds), static_cast<unsigned long long>(c.fcu_losses));
  if (fcu_port.disconnects() > 0)
    std::printf("FCU serial port: %u disconnects, %u reopened (%u attempts)\n", fcu_port.disconnects(),
                fcu_port.reopens(), fcu_port.reopen_attempts());
  platform.tlog_file.close();
  return 0;
}
