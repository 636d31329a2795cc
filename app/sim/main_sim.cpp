// kestrel-sim: the real Application (same task table, modules and MAVLink bytes as on the
// board) against HAL fakes backed by the simulated world (hal/sim), in virtual time: the
// executive's sleep_until_ns advances the world, so the run is deterministic per seed and
// faster than real time. Reproduces the paper's "Results" experiment (a target driving a
// square, camera pitched 45 deg down) and the other bundled scenarios, and reports how well
// Kestrel follows: summary.json (deterministic), timing.json (wall-clock figures), errors.csv,
// SVG plots (the paper's Fig. 9 analogue and a top-down path plot), an annotated Y4M video
// (MP4 too when ffmpeg is on PATH) and the FCU link .tlog.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "algo/control/virtual_frame.h"
#include "app/core/app_config.h"
#include "app/core/application.h"
#include "app/core/cli_args.h"
#include "app/eval/mot_metrics.h"
#include "app/sim/malloc_counter.h"
#include "app/sim/sim_report.h"
#include "app/sim/suite.h"
#include "hal/linux/udp_link.h"
#include "hal/mavlink/tlog.h"
#include "hal/sim/scenario.h"
#include "hal/sim/simulator.h"

#ifndef KESTREL_SIM_SCENARIO_DIR
#define KESTREL_SIM_SCENARIO_DIR "app/sim/scenarios"
#endif

namespace {
using namespace kestrel;
namespace hs = kestrel::hal::sim;
namespace rep = kestrel::app::sim;

struct Options {
  std::string scenario = "square";
  long long seed = -1;
  double duration = -1;
  std::string out;
  std::string config;  // Kestrel's YAML (empty: the compiled-in defaults)
  bool video = true;
  bool full_video = false;
  bool suite = false;
  rep::SuiteOptions suite_opt;
  bool realtime = false;
  std::string gcs_udp;
};

// Whole-string numbers only ("12abc", "nan", "" are refused).
bool parse_ll(const char* s, long long& v) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s, &end, 10);
  if (errno != 0 || end == s || *end != 0) return false;
  v = x;
  return true;
}
bool parse_pos_double(const char* s, double& v) {
  char* end = nullptr;
  const double x = std::strtod(s, &end);
  if (end == s || *end != 0 || !std::isfinite(x) || x <= 0) return false;
  v = x;
  return true;
}
std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t b = std::min(s.find(',', a), s.size());
    if (b > a) out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

void usage() {
  std::printf(
      "usage: kestrel-sim [--scenario NAME|FILE] [--seed N] [--duration S] [--config FILE] [--out DIR] [--no-video]\n"
      "       kestrel-sim --suite [--scenarios A,B,..] [--seeds 1,2,3] [--jobs N] [--config FILE]\n"
      "                   [--known-gaps FILE] [--out DIR]\n"
      "  --scenario    bundled scenario name (%s/NAME.yaml) or a YAML file; default square\n"
      "  --seed        overrides the scenario's seed (same seed -> byte-identical summary.json)\n"
      "  --duration    overrides the scenario's duration, seconds of virtual time\n"
      "  --config      Kestrel's YAML (as on the board); default: the compiled-in defaults, which are\n"
      "                app/kestrel/kestrel.example.yaml. The scenario sets the simulated hardware.\n"
      "  --out         output folder; default out/sim/<scenario> (out/suite with --suite)\n"
      "  --no-video    skip the annotated video\n"
      "  --full-video  the annotated video as video.y4m at full size and rate (~1 GB a 75 s run);\n"
      "                default: video.mp4 through ffmpeg, or a half-size, half-rate video.y4m\n"
      "  --realtime    pace the virtual time with the wall clock (for a ground station)\n"
      "  --gcs-udp HOST:PORT  a ground station over UDP, like a SITL: the simulated autopilot's\n"
      "                streams and Kestrel's camera component; the GCS starts following (no\n"
      "                scripted start or designation), and the followed car's true image box is printed\n"
      "                (\"truth t=.. box x0 y0 x1 y1\", normalized 0..1) twice a second\n"
      "  --list        list the bundled scenarios\n"
      "  --suite       every bundled scenario x seeds at full length, in parallel child runs; prints a\n"
      "                table and writes suite.json (per run and totals)\n"
      "  --known-gaps  with --suite: runs listed there may fail their criteria (exit 1 if another does)\n"
      "  --binary      with --suite: the kestrel-sim the runs use (default: this one; to compare builds)\n"
      "  --markdown F  with --suite: also the table as Markdown in F (docs/results.md)\n",
      KESTREL_SIM_SCENARIO_DIR);
}

bool mkdirs(const std::string& p) {  // host-side output folders (not the loop)
  std::error_code ec;
  std::filesystem::create_directories(p, ec);
  return !ec;
}

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Everything the per-frame observer needs (runs inside the sim clock's sleep, outside tasks).
struct Run {
  hs::Scenario sc;
  hs::Simulator* sim = nullptr;
  app::Application* app = nullptr;
  rep::Recorder rec;
  Eigen::Matrix3f r_cb = Eigen::Matrix3f::Identity();
  Eigen::Matrix3f r_hv = Eigen::Matrix3f::Identity();
  Eigen::Vector2f eps_d = Eigen::Vector2f(0, -1);
  std::uint64_t last_vision_seq = 0;
  hal::mavlink::TlogWriter* tlog = nullptr;
  int tlog_fd = -1;
  std::FILE* trace = nullptr;  // KESTREL_SIM_TRACE=FILE: one line per vision frame (debugging)
  // The trace scores the frame vision processed, which is older than the one just captured.
  std::array<hs::FrameTruth, 4> trace_truth{};
  bool print_truth = false;  // --gcs-udp: the followed car's image box on stdout
  double next_truth_s = 0;
};

void on_frame(void* ctx, const hs::FrameTruth& truth, const hs::Renderer& r) {
  Run& run = *static_cast<Run*>(ctx);
  // Ground-truth follow error in the virtual image plane, eq. (13) with the true attitude.
  rep::FrameSample s;
  s.t_s = static_cast<double>(truth.t_capture_ns) * 1e-9;
  s.counter = truth.counter;
  s.veh_ned = truth.p_ned;
  s.yaw_rad = hs::yaw_of(truth.q_nb);
  const int fi = run.sim->world().followed_index();
  if (fi >= 0) {
    const hs::TargetTruth& tt = truth.targets[static_cast<std::size_t>(fi)];
    s.tgt_ne = tt.centre_ned.head<2>();
    s.tgt_speed = tt.vel_ne.norm();
    s.tgt_heading = tt.heading_rad;
    algo::Attitude att;
    att.q_nb = truth.q_nb.cast<float>();
    att.rates_body = truth.omega_b.cast<float>();
    att.valid = true;
    algo::VirtualGeometry g;
    if (algo::compute_virtual_geometry(att, run.r_cb, run.r_hv, g) == algo::VirtualFrameStatus::kOk) {
      Eigen::Matrix3d R_nc;
      Eigen::Vector3d c_n;
      r.camera_pose(truth.p_ned, truth.q_nb, R_nc, c_n);
      const Eigen::Vector3f pv = g.r_nv.transpose() * (tt.centre_ned - c_n).cast<float>();
      if (pv.z() > 0.1f) {
        const Eigen::Vector2f ev = pv.head<2>() / pv.z();
        s.err = (ev - run.eps_d).cast<double>();
        s.err_valid = true;
      }
    }
    s.in_image = tt.in_image;
    s.visible = tt.visible;
  }
  s.state = static_cast<int>(run.app->follow_status().state);
  if (run.print_truth && fi >= 0 && s.t_s >= run.next_truth_s) {
    rep::HeapPause p;
    run.next_truth_s = s.t_s + 0.5;
    const hs::TargetTruth& tt = truth.targets[static_cast<std::size_t>(fi)];
    const auto& k = r.camera().intrinsics();  // the sim camera is a pinhole unless a scenario says otherwise
    auto u = [&](double x) { return (k.fx * x + k.cx) / k.width; };
    auto v = [&](double y) { return (k.fy * y + k.cy) / k.height; };
    std::printf("truth t=%.2f in_image=%d box %.4f %.4f %.4f %.4f vehicle %.2f %.2f %.2f state %d\n", s.t_s,
                tt.in_image ? 1 : 0, u(tt.box_min.x()), v(tt.box_min.y()), u(tt.box_max.x()), v(tt.box_max.y()),
                truth.p_ned.x(), truth.p_ned.y(), truth.p_ned.z(), s.state);
    std::fflush(stdout);
  }
  run.rec.on_capture(s, truth, r);
  if (run.trace != nullptr) run.trace_truth[truth.counter % run.trace_truth.size()] = truth;
  // The Application processed a new frame since the last capture: score its tracks.
  const std::uint64_t seq = run.app->vision_frame_seq();
  if (seq != run.last_vision_seq) {
    run.last_vision_seq = seq;
    run.rec.on_vision(*run.app, *run.sim);
    if (run.trace != nullptr) {
      rep::HeapPause p;
      const auto& v = run.app->vision();
      const std::uint64_t fc = run.app->last_frame().frame_counter;
      const hs::FrameTruth* tp = &truth;
      for (const auto& t : run.trace_truth)
        if (t.counter == fc) tp = &t;
      const hs::FrameTruth& tr = *tp;
      const auto& d = run.app->frontend_debug();
      std::fprintf(run.trace, "%.3f fe=%s feat=%zu inH=%zu inE=%zu mov=%zu z=%zu tracks=%zu sel=%d/%u state=%d tgt=(%.3f,%.3f)",
                   s.t_s, algo::to_string(v.frontend_status), d.features.size(), d.n_inliers_h, d.n_inliers_e,
                   d.n_moving, v.scan.z.size(), v.tracks.tracks.size(), v.selection.has_target ? 1 : 0,
                   v.selection.selected_id, s.state,
                   fi >= 0 ? tr.targets[static_cast<std::size_t>(fi)].eps_c.x() : 0.0,
                   fi >= 0 ? tr.targets[static_cast<std::size_t>(fi)].eps_c.y() : 0.0);
      {
        const auto& fs = run.app->follow_status();
        const auto& sp = run.app->setpoint();
        std::fprintf(run.trace, " ev(%.2f,%.2f) evd(%.2f,%.2f) a(%.2f,%.2f) vsp(%.2f,%.2f) vv(%.2f,%.2f) yaw %.2f yd %.2f sp%d", fs.eps_v.x(), fs.eps_v.y(),
                     fs.eps_dot_v.x(), fs.eps_dot_v.y(), sp.accel_ned.x(), sp.accel_ned.y(), sp.vel_ned.x(), sp.vel_ned.y(), tr.v_ned.x(), tr.v_ned.y(),
                     fs.yaw_rad, fs.yaw_desired_rad, static_cast<int>(sp.mode));
        std::fprintf(run.trace, " w(%.3f,%.3f,%.3f) vt(%.2f,%.2f) cv%d yr %.2f", tr.omega_b.x(), tr.omega_b.y(), tr.omega_b.z(),
                     fs.v_target_ned.x(), fs.v_target_ned.y(), fs.course_valid ? 1 : 0, sp.yaw_rate_rps);
      }
      std::fprintf(run.trace, " res %.3f eta1 %.3f noise %.3f", d.residual_px, d.eta1_px, d.noise_px);
      {
        const auto& fst = run.app->pipeline().frontend().tracker().stats();
        std::fprintf(run.trace, " klt(kept %d lost %d fb %d det %d pruned %d)", fst.tracked, fst.lost, fst.lost_fb, fst.detected, fst.pruned);
      }
      std::fprintf(run.trace, " stat=%s(%d/%d p%.3f,%.3f)", algo::to_string(v.stationary.status), v.stationary.alive,
                   v.stationary.noted, v.stationary.pos.x(), v.stationary.pos.y());
      for (const auto& z : v.scan.z) std::fprintf(run.trace, " z(%.3f,%.3f)", z.pos.x(), z.pos.y());
      // Homography transfer residuals (px) of the features on the followed target vs the rest.
      if (fi >= 0 && v.motion.valid) {
        const auto& tt = tr.targets[static_cast<std::size_t>(fi)];
        const auto& k = run.sim->renderer().camera().intrinsics();
        const Eigen::Matrix3d K = (Eigen::Matrix3d() << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1).finished();
        const Eigen::Matrix3d Hp = K * v.motion.H.cast<double>() * K.inverse();
        double on_sum = 0, off_sq = 0, off_max = 0;
        Eigen::Vector2d on_c = Eigen::Vector2d::Zero(), mv_c = Eigen::Vector2d::Zero();
        int on_n = 0, on_mov = 0, off_n = 0, off_mov = 0;
        for (const auto& f : d.features) {
          const Eigen::Vector3d q = Hp * Eigen::Vector3d(f.prev_px.x(), f.prev_px.y(), 1);
          const double r = (f.cur_px.cast<double>() - q.head<2>() / q.z()).norm();
          const Eigen::Vector2d en((f.cur_px.x() - k.cx) / k.fx, (f.cur_px.y() - k.cy) / k.fy);
          const bool on = (en.array() >= tt.box_min.array()).all() && (en.array() <= tt.box_max.array()).all();
          const bool mv = f.label == algo::MotionLabel::kMoving;
          if (on) { on_sum += r; ++on_n; on_mov += mv; on_c += en; if (mv) mv_c += en; }
          else { off_sq += r * r; off_max = std::max(off_max, r); ++off_n; off_mov += mv; }
        }
        std::fprintf(run.trace, " | on %d (mov %d) r_mean %.2f | off %d (mov %d) r_rms %.3f r_max %.2f", on_n, on_mov,
                     on_n ? on_sum / on_n : 0.0, off_n, off_mov, off_n ? std::sqrt(off_sq / off_n) : 0.0, off_max);
        // Where the features on the target lie against its centre's projection (undistorted
        // normalized; distortion is small at the centre): all, the moving ones, the box's middle.
        const Eigen::Vector2d bc = 0.5 * (tt.box_min + tt.box_max) - tt.eps_c;
        if (on_n > 0) on_c = on_c / on_n - tt.eps_c;
        if (on_mov > 0) mv_c = mv_c / on_mov - tt.eps_c;
        std::fprintf(run.trace, " cen on(%.3f,%.3f) mov(%.3f,%.3f) box(%.3f,%.3f)", on_c.x(), on_c.y(), mv_c.x(), mv_c.y(), bc.x(), bc.y());
      }
      for (const auto& tk : v.tracks.tracks) {
        std::fprintf(run.trace, " T%u%s%s(%.3f,%.3f v%.2f,%.2f ir%.2f)", tk.id, tk.good ? "g" : "", tk.stationary ? "s" : "", tk.pos.x(), tk.pos.y(),
                     tk.vel.x(), tk.vel.y(), tk.inlier_ratio);
        // The selected track: time since its update, the measured velocity, the box.
        if (tk.id != 0 && tk.id == v.selection.selected_id)
          std::fprintf(run.trace, "[sel su%.2f mv%d(%.3f,%.3f) bx(%.3f,%.3f)]", tk.since_update_s, tk.meas_vel_valid ? 1 : 0,
                       tk.meas_vel.x(), tk.meas_vel.y(), tk.box.width(), tk.box.height());
      }
      std::fprintf(run.trace, "\n");
    }
  }
  if (run.tlog != nullptr && run.tlog_fd >= 0 && run.tlog->size() > hal::mavlink::TlogWriter::kCapacity / 2) {
    (void)run.tlog->flush(run.tlog_fd);
    run.tlog->clear();
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "kestrel-sim: %s needs a value\n", what);
        std::exit(2);
      }
      return argv[++i];
    };
    auto bad = [&](const char* what, const char* v) {
      std::fprintf(stderr, "kestrel-sim: %s '%s' is not valid\n", what, v);
      std::exit(2);
    };
    if (a == "--scenario") opt.scenario = need("--scenario");
    else if (a == "--seed") {
      const char* v = need("--seed");
      if (!parse_ll(v, opt.seed) || opt.seed < 0 || opt.seed > 4294967295LL) bad("--seed (0 .. 4294967295)", v);
    } else if (a == "--duration") {
      const char* v = need("--duration");
      if (!parse_pos_double(v, opt.duration) || opt.duration > 36000) bad("--duration (seconds, > 0, <= 36000)", v);
    } else if (a == "--config") opt.config = need("--config");
    else if (a == "--out") opt.out = need("--out");
    else if (a == "--no-video") opt.video = false;
    else if (a == "--realtime") opt.realtime = true;
    else if (a == "--gcs-udp") opt.gcs_udp = need("--gcs-udp");
    else if (a == "--full-video") opt.full_video = true;
    else if (a == "--suite") opt.suite = true;
    else if (a == "--scenarios") opt.suite_opt.scenarios = split_list(need("--scenarios"));
    else if (a == "--known-gaps") opt.suite_opt.known_gaps = need("--known-gaps");
    else if (a == "--binary") opt.suite_opt.self_exe = need("--binary");
    else if (a == "--markdown") opt.suite_opt.markdown = need("--markdown");
    else if (a == "--seeds") {
      const char* v = need("--seeds");
      opt.suite_opt.seeds.clear();
      for (const auto& e : split_list(v)) {
        long long x = 0;
        if (!parse_ll(e.c_str(), x) || x < 0) bad("--seeds (comma-separated seeds)", v);
        opt.suite_opt.seeds.push_back(x);
      }
      if (opt.suite_opt.seeds.empty()) bad("--seeds", v);
    } else if (a == "--jobs") {
      const char* v = need("--jobs");
      long long j = 0;
      if (!parse_ll(v, j) || j < 1 || j > 256) bad("--jobs (1 .. 256)", v);
      opt.suite_opt.jobs = static_cast<int>(j);
    } else if (a == "--list") {
      std::printf("bundled scenarios in %s:", KESTREL_SIM_SCENARIO_DIR);
      for (const auto& n : rep::bundled_scenarios(KESTREL_SIM_SCENARIO_DIR)) std::printf(" %s", n.c_str());
      std::printf("\n");
      return 0;
    } else if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "kestrel-sim: unknown argument '%s' (try --help)\n", a.c_str());
      return 2;
    }
  }
  if (opt.suite) {
    rep::SuiteOptions so = opt.suite_opt;
    std::error_code ec;
    if (so.self_exe.empty()) so.self_exe = std::filesystem::read_symlink("/proc/self/exe", ec).string();
    if (so.self_exe.empty()) so.self_exe = argv[0];
    so.scenario_dir = KESTREL_SIM_SCENARIO_DIR;
    so.config = opt.config;
    if (!opt.out.empty()) so.out = opt.out;
    so.command = "kestrel-sim";
    for (int k = 1; k < argc; ++k) {
      so.command.push_back(' ');
      so.command.append(argv[k]);
    }
    return rep::run_suite(so);
  }
  cv::setNumThreads(0);  // one core, deterministic
  std::signal(SIGPIPE, SIG_IGN);  // a failing ffmpeg pipe is reported, not fatal
  static Run run;
  std::vector<std::string> errors;
  if (!hs::load_scenario(opt.scenario, KESTREL_SIM_SCENARIO_DIR, run.sc, errors)) {
    for (const auto& e : errors) std::fprintf(stderr, "kestrel-sim: %s\n", e.c_str());
    return 2;
  }
  hs::Scenario& sc = run.sc;
  if (opt.seed >= 0) {
    sc.sim.seed = static_cast<std::uint64_t>(opt.seed);
    sc.sim.world.seed = sc.sim.seed;
  }
  if (opt.duration > 0) sc.duration_s = opt.duration;
  if (opt.out.empty()) opt.out = "out/sim/" + sc.name;
  if (!mkdirs(opt.out)) {
    std::fprintf(stderr, "kestrel-sim: cannot create output folder %s\n", opt.out.c_str());
    return 2;
  }
  sc.sim.colour = opt.video;

  // Kestrel's configuration: the user's YAML (--config) or the compiled-in defaults; then the
  // scenario's simulated hardware (its app_config may only hold hardware keys, and the camera's
  // size, rate and mount come from the scenario's camera).
  app::AppConfig cfg;
  for (int which = 0; which < 2; ++which) {
    const std::string& path = which == 0 ? opt.config : sc.app_config;
    if (path.empty()) continue;
    std::vector<std::string> errs;
    if (which == 1) app::check_hardware_only(path, errs);
    if (errs.empty()) (void)app::load_app_config(path, cfg, errs);
    if (!errs.empty()) {
      for (const auto& e : errs) std::fprintf(stderr, "kestrel-sim: %s: %s\n", path.c_str(), e.c_str());
      return 2;
    }
  }
  const auto& ki = sc.sim.camera.intrinsics;
  cfg.camera.width = ki.width;
  cfg.camera.height = ki.height;
  cfg.camera.hfov_deg = 2.0 * std::atan(0.5 * ki.width / ki.fx) * 180.0 / 3.14159265358979323846;
  cfg.camera.calibration.clear();
  cfg.camera.fps = sc.sim.camera.fps;
  cfg.mount.pitch_down_deg = sc.sim.camera.mount.pitch_down_rad * 180.0 / 3.14159265358979323846;
  app::apply_mount(cfg);
  if (sc.height_sp_m > 0) cfg.control.height.height_sp_m = static_cast<float>(sc.height_sp_m);
  cfg.fcu.dry_run = false;
  static hal::linux_hal::UdpLink gcs_udp;
  if (!opt.gcs_udp.empty()) {
    // Like a SITL for a ground station: the GCS streams, and the GCS decides when to follow.
    sc.sim.fcu.gcs_streams = true;
    sc.sim.fcu.start_follow_s = -1;
    sc.sim.fcu.restart_follow_s = -1;
    sc.sim.designations.clear();  // the ground station designates, not the scenario's operator
    cfg.auto_engage = false;
    cfg.gcs.udp = opt.gcs_udp;
    if (const auto us = gcs_udp.open(opt.gcs_udp.c_str()); us != hal::linux_hal::UdpStatus::kOk) {
      std::fprintf(stderr, "kestrel-sim: --gcs-udp %s: %s\n", opt.gcs_udp.c_str(), hal::linux_hal::to_string(us));
      return 2;
    }
    run.print_truth = true;
  }
  for (double d : ki.dist) {
    if (d != 0.0) {
      std::fprintf(stderr, "kestrel-sim: note: the sim camera has lens distortion; Kestrel is configured as a "
                           "pinhole (pass a calibration through app_config to model it)\n");
      break;
    }
  }

  auto sim = std::make_unique<hs::Simulator>();
  const char* why = nullptr;
  if (!sim->init(sc.sim, &why)) {
    std::fprintf(stderr, "kestrel-sim: scenario %s: %s\n", sc.name.c_str(), why ? why : "init failed");
    return 2;
  }
  static hal::mavlink::TlogWriter tlog;
  static rt::ThreadCpuClock cost_clock;
  app::AppHal hal;
  hal.camera = &sim->camera();
  hal.fcu_link = &sim->companion_link();
  hal.clock = &sim->clock();
  hal.cost_clock = &cost_clock;
  hal.tlog = &tlog;
  hal.tlog_epoch_offset_us = 1767225600LL * 1000000;  // virtual time 0 = 2026-01-01T00:00:00Z (deterministic)
  if (gcs_udp.is_open()) hal.gcs_link = &gcs_udp;
  auto application = std::make_unique<app::Application>(cfg, hal);
  std::string err;
  if (!application->init(err)) {
    std::fprintf(stderr, "kestrel-sim: Application init: %s\n", err.c_str());
    return 2;
  }
  run.sim = sim.get();
  run.app = application.get();
  run.r_cb = cfg.control.mount_r_cb;
  (void)algo::virtual_from_mount(run.r_cb, run.r_hv);
  run.eps_d = cfg.control.position.eps_d_v;
  run.tlog = &tlog;
  const std::string tlog_path = opt.out + "/fcu_link.tlog";
  run.tlog_fd = ::open(tlog_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!run.rec.init(sc, *sim, opt.out, opt.video, opt.full_video, err)) {
    std::fprintf(stderr, "kestrel-sim: %s\n", err.c_str());
    return 2;
  }
  if (const char* tp = std::getenv("KESTREL_SIM_TRACE"); tp != nullptr && *tp != 0) run.trace = std::fopen(tp, "w");
  sim->set_frame_observer(&on_frame, &run);

  // Run in virtual time, one second per chunk (progress bar on a terminal).
  rt::Executive& ex = application->executive();
  const auto frames_per_s = static_cast<std::uint64_t>(std::llround(1e6 / app::kMinorUs));
  const auto total = static_cast<std::uint64_t>(sc.duration_s * 1e6 / app::kMinorUs);
  const bool tty = ::isatty(1) != 0;
  // Warm-up: the first second runs unarmed (first-use allocations of stdio, OpenCV, ...).
  std::uint64_t done = 0;
  const double w0 = wall_s();
  std::uint64_t heap0 = 0;
  bool armed = false;
  while (done < total) {
    // --realtime: one minor frame at a time, then wait for the wall clock to catch up.
    const std::uint64_t n = opt.realtime ? 1 : std::min(frames_per_s, total - done);
    ex.run_frames(n);
    done += n;
    if (opt.realtime) {
      const double ahead = done * app::kMinorUs * 1e-6 - (wall_s() - w0);
      if (ahead > 0) ::usleep(static_cast<useconds_t>(ahead * 1e6));
      if (done % frames_per_s != 0 && done < total) continue;
    }
    if (!armed) {
      heap0 = rep::heap_count();
      rep::heap_counter_arm(true);
      armed = true;
    }
    if (tty) {
      rep::HeapPause p;
      const int bar = static_cast<int>(40.0 * done / total);
      std::printf("\r  [%.*s%*s] %3d%%  t = %6.1f / %.1f s", bar, "########################################",
                  40 - bar, "", static_cast<int>(100.0 * done / total), done * app::kMinorUs * 1e-6, sc.duration_s);
      std::fflush(stdout);
    }
  }
  rep::heap_counter_arm(false);
  const std::uint64_t heap_after_init = rep::heap_count() - heap0;
  const double wall = wall_s() - w0;
  if (tty) std::printf("\n");
  if (run.tlog_fd >= 0) {
    (void)tlog.flush(run.tlog_fd);
    ::close(run.tlog_fd);
  }
  rep::RunTotals tot;
  tot.heap_after_init = heap_after_init;
  tot.heap_counter_live = rep::heap_counter_live();
  tot.wall_s = wall;
  tot.sim_s = done * app::kMinorUs * 1e-6;
  const int rc = run.rec.finish(*application, *sim, tot, opt.out);
  return rc;
}
