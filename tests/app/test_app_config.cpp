#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "app/config/calibration.h"
#include "app/core/app_config.h"

using namespace kestrel;

namespace {
std::string write(const std::string& name, const std::string& body) {
  const std::string p = "/tmp/kestrel_cfg_" + name + ".yaml";
  std::ofstream(p) << "%YAML:1.0\n---\n" << body;
  return p;
}
bool has(const std::vector<std::string>& errs, const std::string& what) {
  for (const auto& e : errs)
    if (e.find(what) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("the shipped example config loads without errors and matches the module defaults") {
  app::AppConfig cfg;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", cfg, errs));
  REQUIRE(errs.empty());
  const app::AppConfig defaults;
  REQUIRE(cfg.fcu.baud == 921600);
  REQUIRE(cfg.control.position.k1 == defaults.control.position.k1);
  REQUIRE(cfg.tracker.window_scans == defaults.tracker.window_scans);
  REQUIRE(cfg.frontend.features.target_features == defaults.frontend.features.target_features);
  REQUIRE(cfg.frontend.cluster_far_px == defaults.frontend.cluster_far_px);
  REQUIRE(cfg.frontend.cluster_flow_tol_px == defaults.frontend.cluster_flow_tol_px);
  REQUIRE(cfg.tracker.init_cov_scale == defaults.tracker.init_cov_scale);
  REQUIRE(cfg.control.position.fd_meas_vel_tau_s == defaults.control.position.fd_meas_vel_tau_s);
  REQUIRE(cfg.tracker.init_max_chi2_per_dof == defaults.tracker.init_max_chi2_per_dof);
  REQUIRE(cfg.tracker.partial_var_scale == defaults.tracker.partial_var_scale);
  REQUIRE(cfg.tracker.extent_shrink_alpha == defaults.tracker.extent_shrink_alpha);
  REQUIRE(cfg.tracker.birth_meas_vel_var == defaults.tracker.birth_meas_vel_var);
  REQUIRE(cfg.frontend.cluster_box_weight == defaults.frontend.cluster_box_weight);
  REQUIRE(cfg.control.position.fd_seed == defaults.control.position.fd_seed);
  REQUIRE(cfg.select.reid_enabled);
  REQUIRE(cfg.mount.pitch_down_deg == 45.0);
  REQUIRE(cfg.fcu.on_stop_mode == defaults.fcu.on_stop_mode);
  REQUIRE(cfg.gcs.udp == defaults.gcs.udp);
  REQUIRE(cfg.gcs.camera_component_id == defaults.gcs.camera_component_id);
  REQUIRE(cfg.gcs.params_file == defaults.gcs.params_file);
  REQUIRE(cfg.gcs.tlog_max_mib == defaults.gcs.tlog_max_mib);
}

TEST_CASE("the gcs section and fcu.on_stop_mode: values, errors that name the key") {
  app::AppConfig cfg;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config(write("gcs_ok", "fcu:\n  on_stop_mode: position\ngcs:\n  udp: \"127.0.0.1:14550\"\n"
                                               "  camera_component_id: 101\n  params_file: /tmp/p.txt\n"
                                               "  tlog_max_mib: 8\n"),
                               cfg, errs));
  REQUIRE(cfg.fcu.on_stop_mode == kestrel::hal::mavlink::StopMode::kPosition);
  REQUIRE(cfg.gcs.udp == "127.0.0.1:14550");
  REQUIRE(cfg.gcs.camera_component_id == 101);
  REQUIRE(cfg.gcs.params_file == "/tmp/p.txt");
  REQUIRE(cfg.gcs.tlog_max_mib == 8);
  app::AppConfig bad;
  errs.clear();
  REQUIRE_FALSE(app::load_app_config(write("gcs_bad", "fcu:\n  on_stop_mode: land\ngcs:\n  udp: localhost\n"
                                                      "  camera_component_id: 191\n"),
                                     bad, errs));
  REQUIRE(has(errs, "fcu.on_stop_mode: 'land' is not one of none | loiter | position | altitude"));
  REQUIRE(has(errs, "gcs.udp: 'localhost' is not HOST:PORT"));
  REQUIRE(has(errs, "gcs.camera_component_id:"));
}

TEST_CASE("config values are read with their types") {
  app::AppConfig cfg;
  std::vector<std::string> errs;
  const auto p = write("values", R"(camera:
  source: y4m
  device: clip.y4m
  width: 1280
  height: 720
fcu:
  dry_run: true
  baud: 57600
control:
  k1: 2.0
  fd_meas_vel_tau_s: 0.2
  fd_seed: measurement
  eps_d: [0.1, -0.8]
  output: velocity
  auto_engage: true
selection:
  policy: user
tracker:
  init_cov_scale: 3.0
  partial_var_scale: 0.25
  extent_shrink_alpha: 0.05
  birth_meas_vel_var: 0.001
frontend:
  classifier: paper
  cluster_box_weight: 0.75
  cluster_far_px: 60
  cluster_flow_tol_px: 0.5
mount:
  pitch_down_deg: 30
)");
  REQUIRE(app::load_app_config(p, cfg, errs));
  REQUIRE(cfg.camera.source == app::CameraSource::kY4m);
  REQUIRE(cfg.camera.width == 1280);
  REQUIRE(cfg.fcu.dry_run);
  REQUIRE(cfg.fcu.baud == 57600);
  REQUIRE(cfg.control.position.k1 == 2.0f);
  REQUIRE(cfg.control.position.eps_d_v.x() == Approx(0.1f));
  REQUIRE(cfg.control.output == algo::OutputMode::kVelocity);
  REQUIRE(cfg.auto_engage);
  REQUIRE(cfg.select.policy == algo::SelectPolicy::kUserId);
  REQUIRE(cfg.frontend.seg.mode == algo::MotionSegMode::kPaperTwoTest);
  REQUIRE(cfg.tracker.init_cov_scale == 3.0);
  REQUIRE(cfg.control.position.fd_meas_vel_tau_s == 0.2f);
  REQUIRE(cfg.frontend.cluster_far_px == 60.0);
  REQUIRE(cfg.frontend.cluster_flow_tol_px == 0.5);
  REQUIRE(cfg.frontend.cluster_box_weight == 0.75);
  REQUIRE(cfg.tracker.partial_var_scale == 0.25);
  REQUIRE(cfg.tracker.extent_shrink_alpha == 0.05);
  REQUIRE(cfg.tracker.birth_meas_vel_var == 0.001);
  REQUIRE(cfg.control.position.fd_seed == algo::FdSeed::kMeasurement);
  // The mount reaches both the controller (body -> camera) and the front end (camera -> body).
  const Eigen::Matrix3f r = cfg.control.mount_r_cb * cfg.frontend.q_body_cam.toRotationMatrix();
  REQUIRE((r - Eigen::Matrix3f::Identity()).norm() < 1e-5f);
  app::AppConfig def;
  app::apply_mount(def);
  REQUIRE((def.control.mount_r_cb - cfg.control.mount_r_cb).norm() > 0.1f);  // 30 deg differs from 45
}

TEST_CASE("every config error names its key, and all are reported at once") {
  app::AppConfig cfg;
  std::vector<std::string> errs;
  const auto p = write("bad", R"(camera:
  source: usb
  width: -3
  hfov_deg: "wide"
fcu:
  baud: 12345
  dry_run: maybe
control:
  eps_d: [1]
  k1: 0
  yaw_rate_max_rps: 0.5
  yaw_rate_max_rps: 0.3
gimbal:
  pitch: 3
tracker:
  window_scans: 1000
  colour: red
)");
  REQUIRE_FALSE(app::load_app_config(p, cfg, errs));
  REQUIRE(has(errs, "camera.source: 'usb' is not one of v4l2 | y4m"));
  REQUIRE(has(errs, "camera.width:"));
  REQUIRE(has(errs, "camera.hfov_deg: must be a number"));
  REQUIRE(has(errs, "fcu.baud: 12345 is not a supported baud rate"));
  REQUIRE(has(errs, "fcu.dry_run: must be true or false"));
  REQUIRE(has(errs, "control.eps_d: must be a list of two numbers"));
  REQUIRE(has(errs, "control.k1:"));
  REQUIRE(has(errs, "gimbal: unknown section"));
  REQUIRE(has(errs, "tracker.window_scans:"));
  REQUIRE(has(errs, "tracker.colour: unknown key"));
  REQUIRE(has(errs, "control.yaw_rate_max_rps: given more than once"));
  REQUIRE(errs.size() == 11);
  // Rejected values leave the defaults in place.
  REQUIRE(cfg.fcu.baud == 921600);
  REQUIRE(cfg.camera.width == 640);
}

TEST_CASE("a missing or unparsable config file is an error, not an exception") {
  app::AppConfig cfg;
  std::vector<std::string> errs;
  REQUIRE_FALSE(app::load_app_config("/nonexistent/kestrel.yaml", cfg, errs));
  REQUIRE(has(errs, "cannot open"));
  errs.clear();
  const std::string p = "/tmp/kestrel_cfg_garbage.yaml";
  std::ofstream(p) << "%YAML:1.0\n---\ncamera: [unclosed\n";
  REQUIRE_FALSE(app::load_app_config(p, cfg, errs));
  REQUIRE_FALSE(errs.empty());
}

TEST_CASE("intrinsics come from the calibration file or from the field of view") {
  app::AppConfig cfg;
  algo::CameraIntrinsics k;
  std::string err;
  cfg.camera.width = 640;
  cfg.camera.height = 360;
  cfg.camera.hfov_deg = 90;
  REQUIRE(app::resolve_intrinsics(cfg, k, err));
  REQUIRE(k.fx == Approx(320.0));
  cfg.camera.calibration = "/nonexistent/cal.yaml";
  REQUIRE_FALSE(app::resolve_intrinsics(cfg, k, err));
  REQUIRE(err.find("cal.yaml") != std::string::npos);
}

TEST_CASE("the recorder section: values, defaults from the example, errors that name the key") {
  app::AppConfig ex;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", ex, errs));
  const app::AppConfig defaults;
  REQUIRE_FALSE(ex.recorder.enabled);
  REQUIRE(ex.recorder.ring_mib == defaults.recorder.ring_mib);
  REQUIRE(ex.recorder.flush_kib == defaults.recorder.flush_kib);
  REQUIRE(ex.recorder.frame_decimation == 1);

  app::AppConfig cfg;
  errs.clear();
  REQUIRE(app::load_app_config(write("rec_ok", "recorder:\n  enabled: true\n  dir: /tmp/x\n  prefix: f\n"
                                               "  max_file_mib: 8\n  max_files: 4\n  ring_mib: 4\n"
                                               "  frame_decimation: 2\n  frame_colour: true\n  sync: false\n"
                                               "  flush_kib: 256\n"),
                               cfg, errs));
  REQUIRE(cfg.recorder.enabled);
  REQUIRE(cfg.recorder.dir == "/tmp/x");
  REQUIRE(cfg.recorder.max_file_mib == 8);
  REQUIRE(cfg.recorder.max_files == 4);
  REQUIRE(cfg.recorder.ring_mib == 4);
  REQUIRE(cfg.recorder.frame_decimation == 2);
  REQUIRE(cfg.recorder.frame_colour);
  REQUIRE_FALSE(cfg.recorder.sync);
  REQUIRE(cfg.recorder.flush_kib == 256);

  app::AppConfig bad;
  errs.clear();
  REQUIRE_FALSE(app::load_app_config(
      write("rec_bad", "recorder:\n  ring_mib: 3\n  prefix: a/b\n  flush_kib: 1\n  colour: true\n"), bad, errs));
  REQUIRE(has(errs, "recorder.ring_mib: 3 is not a power of two"));
  REQUIRE(has(errs, "recorder.prefix:"));
  REQUIRE(has(errs, "recorder.flush_kib:"));
  REQUIRE(has(errs, "recorder.colour: unknown key"));
}

TEST_CASE("the stationary section: the example gives the firmware defaults, values are read, errors name the key") {
  app::AppConfig ex;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", ex, errs));
  const algo::StationaryParams d;
  REQUIRE(ex.stationary.enabled == d.enabled);
  REQUIRE(ex.stationary.min_gap_s == Approx(d.min_gap_s));
  REQUIRE(ex.stationary.min_members == d.min_members);
  REQUIRE(ex.stationary.alive_frac == Approx(d.alive_frac));
  REQUIRE(ex.stationary.box_margin == Approx(d.box_margin));
  REQUIRE(ex.stationary.max_hold_s == Approx(d.max_hold_s));

  app::AppConfig cfg;
  errs.clear();
  REQUIRE(app::load_app_config(write("st_ok", "stationary:\n  enabled: false\n  min_gap_s: 0.5\n  min_members: 9\n"
                                              "  alive_frac: 0.3\n  box_margin: 0\n  max_hold_s: 12\n"),
                               cfg, errs));
  REQUIRE_FALSE(cfg.stationary.enabled);
  REQUIRE(cfg.stationary.min_gap_s == Approx(0.5));
  REQUIRE(cfg.stationary.min_members == 9);
  REQUIRE(cfg.stationary.alive_frac == Approx(0.3));
  REQUIRE(cfg.stationary.box_margin == Approx(0.0));
  REQUIRE(cfg.stationary.max_hold_s == Approx(12.0));

  app::AppConfig bad;
  errs.clear();
  REQUIRE_FALSE(app::load_app_config(write("st_bad", "stationary:\n  min_members: 0\n  alive_frac: 2\n  ncc: 1\n"), bad, errs));
  REQUIRE(has(errs, "stationary.min_members:"));
  REQUIRE(has(errs, "stationary.alive_frac:"));
  REQUIRE(has(errs, "stationary.ncc: unknown key"));
}

TEST_CASE("cross-field rules and duplicate sections are errors that name the key") {
  struct Case {
    const char* body;
    const char* key;
  };
  const Case cases[] = {
      {"frontend:\n  lk_window: 12\n", "frontend.lk_window"},
      {"frontend:\n  pyramid_levels: 6\n  lk_window: 31\n", "frontend.pyramid_levels"},
      {"rangefinder:\n  baud: 12345\n", "rangefinder.baud"},
      {"control:\n  height_min_m: 12\n  height_sp_m: 10\n", "control.height_min_m"},
      {"tracker:\n  window_scans: 10\n  min_init_score: 12\n", "tracker.min_init_score"},
      {"control:\n  heading_speed_on_mps: 0.4\n  heading_speed_off_mps: 0.5\n", "control.heading_speed_on_mps"},
      {"fcu:\n  baud: 57600\nfcu:\n  baud: 115200\n", "fcu: section given more than once"},
  };
  int i = 0;
  for (const auto& c : cases) {
    app::AppConfig cfg;
    std::vector<std::string> errs;
    INFO(c.body);
    CHECK_FALSE(app::load_app_config(write("cross" + std::to_string(i++), c.body), cfg, errs));
    CHECK(has(errs, c.key));
  }
}

TEST_CASE("a simulated vehicle's file may set hardware keys only") {
  std::vector<std::string> errs;
  app::check_hardware_only(write("hw_ok", "camera:\n  width: 640\nmount:\n  pitch_down_deg: 30\nfcu:\n  baud: 57600\n"), errs);
  CHECK(errs.empty());
  errs.clear();
  app::check_hardware_only(write("hw_bad", "camera:\n  width: 640\ncontrol:\n  k1: 2\nfcu:\n  dry_run: true\n"), errs);
  CHECK(has(errs, "control: not a hardware section"));
  CHECK(has(errs, "fcu.dry_run: not a hardware key"));
}

TEST_CASE("no bundled scenario changes a behaviour key") {
  // kestrel-sim refuses to run such a scenario; this names the file at once.
  std::vector<std::string> errs;
  for (const auto& e : std::filesystem::directory_iterator("app/sim/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    cv::FileStorage fs(e.path().string(), cv::FileStorage::READ);
    REQUIRE(fs.isOpened());
    const cv::FileNode n = fs["app_config"];
    if (n.empty()) continue;
    app::check_hardware_only((e.path().parent_path() / static_cast<std::string>(n)).string(), errs);
  }
  INFO(errs.size() << " behaviour keys");
  CHECK(errs.empty());
}

TEST_CASE("calibration: ROS camera_calibration ost.yaml (no %YAML header), OpenCV's format, models") {
  auto file = [](const char* name, const std::string& body) {
    const std::string p = std::string("/tmp/kestrel_cal_") + name + ".yaml";
    std::ofstream(p) << body;
    return p;
  };
  const std::string ros_head =
      "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
      "  data: [500.5, 0, 320.25, 0, 501.5, 240.75, 0, 0, 1]\n";
  const std::string ros_tail =
      "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [500, 0, 320, 0, 0, 500, 240, 0, 0, 0, 1, 0]\n";
  algo::CameraIntrinsics k;
  std::string err;
  // plumb_bob, as the ROS calibrator writes it.
  REQUIRE(app::load_calibration(file("ros_pb", ros_head + "distortion_model: plumb_bob\ndistortion_coefficients:\n"
                                               "  rows: 1\n  cols: 5\n  data: [-0.1, 0.02, 0.001, -0.002, 0.003]\n" + ros_tail),
                                k, err));
  REQUIRE(k.width == 640);
  REQUIRE(k.fx == 500.5);
  REQUIRE(k.fy == 501.5);
  REQUIRE(k.cx == 320.25);
  REQUIRE(k.cy == 240.75);
  REQUIRE(k.dist[0] == -0.1);
  REQUIRE(k.dist[4] == 0.003);
  // rational_polynomial: 8 terms, taken when k4..k6 are zero, refused (clearly) otherwise.
  REQUIRE(app::load_calibration(file("ros_rp0", ros_head + "distortion_model: rational_polynomial\n"
                                                "distortion_coefficients:\n  rows: 1\n  cols: 8\n"
                                                "  data: [-0.1, 0.02, 0, 0, 0.003, 0, 0, 0]\n"),
                                k, err));
  REQUIRE(k.dist[4] == 0.003);
  REQUIRE_FALSE(app::load_calibration(file("ros_rp1", ros_head + "distortion_model: rational_polynomial\n"
                                                      "distortion_coefficients:\n  rows: 1\n  cols: 8\n"
                                                      "  data: [-0.1, 0.02, 0, 0, 0.003, 0.5, 0, 0]\n"),
                                      k, err));
  REQUIRE(err.find("rational_polynomial k4..k6") != std::string::npos);
  // equidistant (fisheye): refused with a message that says so, never used as Brown-Conrady.
  REQUIRE_FALSE(app::load_calibration(file("ros_eq", ros_head + "distortion_model: equidistant\n"
                                                     "distortion_coefficients:\n  rows: 1\n  cols: 4\n"
                                                     "  data: [0.1, 0.01, 0.001, 0.0001]\n"),
                                      k, err));
  REQUIRE(err.find("equidistant") != std::string::npos);
  REQUIRE(err.find("fisheye") != std::string::npos);
  // OpenCV's own format still loads.
  REQUIRE(app::load_calibration(file("cv", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                                           "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                                           "  data: [ 400., 0., 319.5, 0., 400., 239.5, 0., 0., 1. ]\n"
                                           "distortion_coefficients: !!opencv-matrix\n  rows: 1\n  cols: 5\n  dt: d\n"
                                           "  data: [ 0.05, -0.01, 0., 0., 0. ]\n"),
                                k, err));
  REQUIRE(k.fx == 400.0);
  REQUIRE(k.dist[0] == 0.05);
  // A malformed matrix names the key.
  REQUIRE_FALSE(app::load_calibration(file("bad", "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n"
                                                  "  cols: 3\n  data: [1, 2]\n"),
                                      k, err));
  REQUIRE(err.find("camera_matrix") != std::string::npos);
}

TEST_CASE("the target section: the example gives the firmware defaults, values are read, errors name the key") {
  app::AppConfig ex;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", ex, errs));
  const algo::target::TargetParams d;
  REQUIRE(ex.target.enabled == d.enabled);
  REQUIRE(ex.target.min_score == Approx(d.min_score));
  REQUIRE(ex.target.reacquire_score == Approx(d.reacquire_score));
  REQUIRE(ex.target.model.template_px == d.model.template_px);
  REQUIRE(ex.target.model.learn_rate == Approx(d.model.learn_rate));
  REQUIRE(ex.target.sigma_px == Approx(d.sigma_px));
  REQUIRE(ex.target.lost_timeout_s == Approx(d.lost_timeout_s));

  app::AppConfig cfg;
  errs.clear();
  REQUIRE(app::load_app_config(write("tg_ok", "target:\n  enabled: false\n  min_score: 0.5\n  reacquire_score: 0.8\n"
                                              "  template_px: 16\n  learn_rate: 0.2\n  sigma_px: 2\n  lost_timeout_s: 5\n"),
                               cfg, errs));
  REQUIRE_FALSE(cfg.target.enabled);
  REQUIRE(cfg.target.min_score == Approx(0.5));
  REQUIRE(cfg.target.reacquire_score == Approx(0.8));
  REQUIRE(cfg.target.model.template_px == 16);
  REQUIRE(cfg.target.model.learn_rate == Approx(0.2));
  REQUIRE(cfg.target.sigma_px == Approx(2.0));
  REQUIRE(cfg.target.lost_timeout_s == Approx(5.0));

  app::AppConfig bad;
  errs.clear();
  REQUIRE_FALSE(app::load_app_config(write("tg_bad", "target:\n  template_px: 99\n  min_score: 0.9\n  reacquire_score: 0.5\n  hog: 1\n"), bad, errs));
  REQUIRE(has(errs, "target.template_px:"));
  REQUIRE(has(errs, "target.reacquire_score: must be at least min_score"));
  REQUIRE(has(errs, "target.hog: unknown key"));
}

TEST_CASE("the gcs section: allow-list, broadcast, signing key file; defaults from the example") {
  app::AppConfig ex;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", ex, errs));
  const app::AppConfig defaults;
  REQUIRE(ex.gcs.allowed_sysids == defaults.gcs.allowed_sysids);
  REQUIRE(ex.gcs.allowed_sysids.empty());
  REQUIRE(ex.gcs.allow_broadcast == defaults.gcs.allow_broadcast);
  REQUIRE(ex.gcs.signing_key == defaults.gcs.signing_key);
  REQUIRE(ex.gcs.require_signing == defaults.gcs.require_signing);
  REQUIRE(ex.gcs.signing_link_id == defaults.gcs.signing_link_id);
  REQUIRE_FALSE(ex.gcs.key.set);

  const std::string key = "/tmp/kestrel_cfg_signing.key";
  std::ofstream(key) << "correct horse battery staple\n";
  REQUIRE(::chmod(key.c_str(), 0600) == 0);
  app::AppConfig cfg;
  errs.clear();
  REQUIRE(app::load_app_config(write("gcs_ok", "gcs:\n  allowed_sysids: [255, 42]\n  allow_broadcast: true\n"
                                               "  signing_key: " + key + "\n  require_signing: false\n"
                                               "  signing_link_id: 3\n"),
                               cfg, errs));
  REQUIRE(cfg.gcs.allowed_sysids == std::vector<int>{255, 42});
  REQUIRE(cfg.gcs.allow_broadcast);
  REQUIRE(cfg.gcs.key.set);
  REQUIRE_FALSE(cfg.gcs.require_signing);
  REQUIRE(cfg.gcs.signing_link_id == 3);

  REQUIRE(::chmod(key.c_str(), 0644) == 0);
  app::AppConfig bad;
  errs.clear();
  REQUIRE_FALSE(app::load_app_config(write("gcs_bad", "gcs:\n  allowed_sysids: [0, 300]\n  signing_key: " + key +
                                                       "\n  sysids: [1]\n"),
                                     bad, errs));
  REQUIRE(has(errs, "gcs.allowed_sysids: elements must be integers in 1 .. 255"));
  REQUIRE(has(errs, "gcs.signing_key: signing key " + key + ": permissions 0644"));
  REQUIRE(has(errs, "must be 0600"));
  REQUIRE(has(errs, "gcs.sysids: unknown key"));
  std::remove(key.c_str());
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

TEST_CASE("the example YAML is the text the parameter tables make (kestrel --print-config)") {
  // Regenerate: build/host-release/app/kestrel/kestrel --print-config > app/kestrel/kestrel.example.yaml
  REQUIRE(slurp("app/kestrel/kestrel.example.yaml") == app::config_yaml());
}

TEST_CASE("the README's key reference is the text the parameter tables make (kestrel --print-params)") {
  // Regenerate: app/kestrel/update_param_docs.sh build/host-release/app/kestrel/kestrel
  const std::string readme = slurp("README.md");
  const std::string begin = "<!-- params:begin (kestrel --print-params) -->\n", end = "<!-- params:end -->";
  const std::size_t a = readme.find(begin), b = readme.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  REQUIRE(readme.substr(a + begin.size(), b - a - begin.size()) == app::config_reference_markdown());
}

TEST_CASE("every key of every table: its default is in range, the example gives it, a value outside is refused by name") {
  app::AppConfig ex;
  std::vector<std::string> errs;
  REQUIRE(app::load_app_config("app/kestrel/kestrel.example.yaml", ex, errs));
  app::AppConfig defaults;
  std::size_t keys = 0;
  for (const auto& s : app::config_sections()) {
    for (const rt::ParamDef& d : s.defs) {
      ++keys;
      const std::string name = std::string(s.name) + "." + d.key;
      INFO(name);
      CHECK(app::format_value(d, s.params(ex)) == app::format_value(d, s.params(defaults)));
      CHECK(d.doc[0] != '\0');
      if (d.kind == rt::ParamKind::kReal || d.kind == rt::ParamKind::kInt) {
        const double v = rt::get_number(d, s.params(defaults));
        CHECK(v >= d.min);
        CHECK(v <= d.max);
        CHECK(d.min < d.max);
        app::AppConfig bad;
        std::vector<std::string> e;
        const double outside = d.max + (d.max - d.min) + 1;
        std::ostringstream yaml;
        yaml.precision(17);
        yaml << s.name << ":\n  " << d.key << ": " << outside << "\n";
        CHECK_FALSE(app::load_app_config(write("range_" + std::to_string(keys), yaml.str()), bad, e));
        CHECK(has(e, name + ":"));
      }
    }
  }
  CHECK(keys == app::config_key_count());
}
