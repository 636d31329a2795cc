#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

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
  association: pda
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
  REQUIRE(cfg.tracker.association == algo::mtt::Association::kProbabilisticData);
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
