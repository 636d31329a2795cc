#include "app/core/app_config.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include <opencv2/core.hpp>

#include "algo/control/virtual_frame.h"
#include "app/config/calibration.h"
#include "hal/mavlink/command_gate.h"

namespace kestrel::app {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// One mapping of the YAML file: typed getters that record which keys were read, range checks,
// and an unknown-key report at the end.
class Section {
 public:
  Section(const cv::FileNode& n, std::string name, std::vector<std::string>& errors)
      : n_(n), name_(std::move(name)), errors_(errors) {
    if (!n_.empty() && !n_.isMap()) err("", "must be a mapping of keys");
  }
  bool present() const { return !n_.empty() && n_.isMap(); }

  template <typename T>
  void num(const char* key, T& v, double lo, double hi) {
    const cv::FileNode k = node(key);
    if (k.empty()) return;
    if (!k.isReal() && !k.isInt()) return err(key, "must be a number");
    const double d = static_cast<double>(k);
    if (!std::isfinite(d) || d < lo || d > hi) {
      return err(key, std::to_string(d) + " is outside " + std::to_string(lo) + " .. " + std::to_string(hi));
    }
    if constexpr (std::is_integral_v<T>) {
      if (d != std::floor(d)) return err(key, "must be an integer");
    }
    v = static_cast<T>(d);
  }
  void flag(const char* key, bool& v) {
    const cv::FileNode k = node(key);
    if (k.empty()) return;
    if (k.isInt()) {
      const int i = static_cast<int>(k);
      if (i == 0 || i == 1) {
        v = i == 1;
        return;
      }
    } else if (k.isString()) {
      const std::string s = static_cast<std::string>(k);
      if (s == "true" || s == "yes" || s == "on") { v = true; return; }
      if (s == "false" || s == "no" || s == "off") { v = false; return; }
    }
    err(key, "must be true or false");
  }
  void text(const char* key, std::string& v) {
    const cv::FileNode k = node(key);
    if (k.empty()) return;
    if (!k.isString()) return err(key, "must be a string");
    v = static_cast<std::string>(k);
  }
  // One of `choices`; returns the index or -1 (key absent or invalid).
  int choice(const char* key, std::initializer_list<const char*> choices) {
    const cv::FileNode k = node(key);
    if (k.empty()) return -1;
    std::string s = k.isString() ? static_cast<std::string>(k) : std::string();
    int i = 0;
    std::string all;
    for (const char* c : choices) {
      if (s == c) return i;
      all += (i ? " | " : "") + std::string(c);
      ++i;
    }
    err(key, "'" + s + "' is not one of " + all);
    return -1;
  }
  void vec2(const char* key, Eigen::Vector2f& v, double lo, double hi) {
    const cv::FileNode k = node(key);
    if (k.empty()) return;
    if (!k.isSeq() || k.size() != 2) return err(key, "must be a list of two numbers [x, y]");
    Eigen::Vector2f out;
    for (int i = 0; i < 2; ++i) {
      const cv::FileNode e = k[i];
      if (!e.isReal() && !e.isInt()) return err(key, "must be a list of two numbers [x, y]");
      const double d = static_cast<double>(e);
      if (!std::isfinite(d) || d < lo || d > hi) return err(key, "element outside " + std::to_string(lo) + " .. " + std::to_string(hi));
      out[i] = static_cast<float>(d);
    }
    v = out;
  }
  // A list of integers in lo..hi (at most max_n).
  void ints(const char* key, std::vector<int>& v, int lo, int hi, std::size_t max_n) {
    const cv::FileNode k = node(key);
    if (k.empty()) return;
    if (!k.isSeq() || k.size() > max_n) return err(key, "must be a list of at most " + std::to_string(max_n) + " integers");
    std::vector<int> out;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const cv::FileNode e = k[static_cast<int>(i)];
      const double d = e.isInt() || e.isReal() ? static_cast<double>(e) : std::nan("");
      if (!std::isfinite(d) || d != std::floor(d) || d < lo || d > hi) {
        return err(key, "elements must be integers in " + std::to_string(lo) + " .. " + std::to_string(hi));
      }
      out.push_back(static_cast<int>(d));
    }
    v = out;
  }
  void error(const char* key, const std::string& what) { err(key, what); }
  void finish() {
    if (!present()) return;
    std::set<std::string> seen;
    for (auto it = n_.begin(); it != n_.end(); ++it) {
      const std::string k = (*it).name();
      if (!used_.count(k)) err(k.c_str(), "unknown key");
      // cv::FileStorage keeps both entries and a lookup returns one of them: name it.
      if (!seen.insert(k).second) err(k.c_str(), "given more than once");
    }
  }

 private:
  cv::FileNode node(const char* key) {
    used_.insert(key);
    return present() ? n_[key] : cv::FileNode();
  }
  void err(const char* key, const std::string& what) {
    errors_.push_back(name_ + (key[0] ? std::string(".") + key : std::string()) + ": " + what);
  }
  cv::FileNode n_;
  std::string name_;
  std::vector<std::string>& errors_;
  std::set<std::string> used_;
};

void read_camera(Section s, CameraConfig& c) {
  if (int i = s.choice("source", {"v4l2", "y4m"}); i >= 0) c.source = static_cast<CameraSource>(i);
  s.text("device", c.device);
  s.num("width", c.width, 16, 8192);
  s.num("height", c.height, 16, 8192);
  s.num("fps", c.fps, 1, 240);
  if (int i = s.choice("pixel_format", {"GREY", "YUYV", "NV12"}); i >= 0) c.pixel_format = i == 0 ? "GREY" : i == 1 ? "YUYV" : "NV12";
  s.text("calibration", c.calibration);
  s.num("hfov_deg", c.hfov_deg, 10, 170);
  s.finish();
}

bool supported_baud(int baud) {
  static const std::set<int> kBauds{9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1500000, 2000000};
  return kBauds.count(baud) != 0;
}

void read_fcu(Section s, FcuConfigFile& f) {
  s.text("port", f.port);
  int baud = f.baud;
  s.num("baud", baud, 1200, 3000000);
  if (supported_baud(baud)) {
    f.baud = baud;
  } else {
    s.error("baud", std::to_string(baud) + " is not a supported baud rate (9600 .. 2000000, e.g. 57600, 115200, 921600)");
  }
  s.num("system_id", f.system_id, 0, 255);
  s.flag("dry_run", f.dry_run);
  s.flag("allow_mode_switch", f.allow_mode_switch);
  s.flag("allow_arm", f.allow_arm);
  if (int i = s.choice("on_stop_mode", {"none", "loiter", "position", "altitude"}); i >= 0)
    f.on_stop_mode = static_cast<hal::mavlink::StopMode>(i);
  s.flag("time_sync", f.time_sync);
  s.text("tlog", f.tlog);
  s.finish();
}


void read_control(Section s, algo::FollowParams& p, bool& auto_engage) {
  s.flag("auto_engage", auto_engage);
  if (int i = s.choice("output", {"acceleration", "velocity"}); i >= 0) p.output = static_cast<algo::OutputMode>(i);
  if (int i = s.choice("los_rate", {"track", "finite_diff"}); i >= 0) p.position.rate_source = static_cast<algo::LosRateSource>(i);
  s.num("k1", p.position.k1, 0.05, 10);
  s.num("k2", p.position.k2, 0.05, 10);
  s.vec2("eps_d", p.position.eps_d_v, -5, 5);
  s.num("accel_max_mps2", p.position.accel_max_mps2, 0.1, 20);
  s.num("vel_max_mps", p.position.vel_max_mps, 0.1, 30);
  s.num("closing_speed_max_mps", p.position.closing_speed_max_mps, 0.1, 30);
  s.num("eps_d_rotation_ff", p.position.eps_d_rotation_ff, 0, 1);
  s.num("fd_tau_s", p.position.fd_tau_s, 0.01, 5);
  if (int i = s.choice("fd_filter", {"lowpass", "alpha_beta"}); i >= 0) p.position.fd_filter = static_cast<algo::FdFilter>(i);
  s.num("fd_omega_rps", p.position.fd_omega_rps, 0.1, 20);
  s.num("fd_zeta", p.position.fd_zeta, 0.1, 3);
  s.num("fd_meas_vel_tau_s", p.position.fd_meas_vel_tau_s, 0, 10);
  if (int i = s.choice("fd_seed", {"difference", "track", "vehicle", "measurement"}); i >= 0) p.position.fd_seed = static_cast<algo::FdSeed>(i);
  s.flag("range_tilt_compensate", p.height.tilt_compensate);
  s.num("height_min_m", p.position.height_min_m, 0.1, 100);
  s.num("height_sp_m", p.height.height_sp_m, 0.5, 120);
  s.num("range_max_m", p.height.range_max_m, 1, 500);
  s.num("yaw_rate_max_rps", p.heading.yaw_rate_max_rps, 0.05, 6);
  s.num("k_yaw", p.heading.k_yaw, 0.05, 20);
  s.flag("yaw_hold_coasting", p.heading.hold_coasting);
  s.num("lost_continue_s", p.lost_continue_s, 0, 30);
  s.num("lost_continue_after_s", p.lost_continue_after_s, 0, 60);
  s.num("lost_continue_decay_s", p.lost_continue_decay_s, 0, 60);
  s.num("lost_continue_tau_s", p.lost_continue_tau_s, 0, 10);
  s.num("lost_continue_tol_mps", p.lost_continue_tol_mps, 0.01, 20);
  s.num("heading_speed_on_mps", p.heading.speed_on_mps, 0, 20);
  s.num("heading_speed_off_mps", p.heading.speed_off_mps, 0, 20);
  s.num("acquire_timeout_s", p.acquire_timeout_s, 0.1, 3600);
  s.num("lost_timeout_s", p.lost_timeout_s, 0.1, 3600);
  s.num("coast_s", p.coast_s, 0, 5);
  s.num("attitude_max_age_s", p.attitude_max_age_s, 0.01, 5);
  s.num("height_max_age_s", p.height_max_age_s, 0.01, 5);
  s.num("target_max_age_s", p.target_max_age_s, 0.01, 5);
  s.finish();
}

void read_tracker(Section s, algo::mtt::TrackerParams& t) {
  s.num("window_scans", t.window_scans, 2, algo::mtt::kMaxWindowScans);
  s.num("max_tracks", t.max_tracks, 1, algo::mtt::kMaxBank);
  s.num("process_noise", t.process_noise, 1e-6, 100);
  s.num("ransac_iterations", t.ransac_iterations, 1, 1000);
  s.num("min_init_score", t.min_init_score, 2, algo::mtt::kMaxWindowScans);
  s.num("early_stop_score", t.early_stop_score, 2, algo::mtt::kMaxWindowScans);
  s.num("init_cov_scale", t.init_cov_scale, 0.1, 100);
  s.num("partial_var_scale", t.partial_var_scale, 0, 1000);
  s.num("extent_shrink_alpha", t.extent_shrink_alpha, 1e-4, 1);
  s.num("birth_meas_vel_var", t.birth_meas_vel_var, 0, 1);
  s.num("init_max_chi2_per_dof", t.init_max_chi2_per_dof, 0.1, 1000);
  s.num("max_speed", t.max_speed, 1e-3, 100);
  s.num("gate", t.gate, 0.5, 1000);
  s.num("track_timeout_s", t.track_timeout_s, 0.05, 60);
  s.num("good_inlier_ratio", t.good_inlier_ratio, 0, 1);
  s.num("good_min_age_s", t.good_min_age_s, 0, 60);
  s.num("keep_inlier_ratio", t.keep_inlier_ratio, 0, 1);
  s.num("good_max_coast_s", t.good_max_coast_s, 0, 60);
  s.num("maneuver_max_q_scale", t.maneuver_max_q_scale, 1, 1e6);
  std::uint64_t seed = t.seed;
  s.num("seed", seed, 0, 9.0e15);
  t.seed = seed;
  s.finish();
}

void read_frontend(Section s, algo::FrontendParams& f) {
  s.num("features", f.features.target_features, 16, algo::kMaxFeatures);
  s.num("grid_cols", f.features.grid_cols, 1, 64);
  s.num("grid_rows", f.features.grid_rows, 1, 64);
  s.num("lk_window", f.features.lk_window, 5, 31);
  s.num("pyramid_levels", f.features.pyramid_levels, 1, 6);
  s.num("fb_threshold_px", f.features.fb_threshold_px, 0.05, 10);
  s.num("fb_gate_px", f.features.fb_gate_px, 0, 10);
  s.num("refresh_cells", f.features.refresh_cells, 0, algo::kMaxGridCells);
  if (int i = s.choice("classifier", {"paper", "parallax"}); i >= 0) f.seg.mode = static_cast<algo::MotionSegMode>(i);
  s.num("eta1_sigmas", f.eta1_sigmas, 1, 20);
  s.num("eta1_min_px", f.eta1_min_px, 0.05, 20);
  s.num("eta2_px", f.eta2_px, 0.1, 50);
  s.num("noise_min_px", f.noise_min_px, 0.01, 10);
  s.num("homography_threshold_px", f.homography_threshold_px, 0.1, 50);
  s.num("max_structure_height_m", f.seg.max_structure_height_m, 0, 500);
  s.num("cluster_radius_px", f.cluster_radius_px, 1, 500);
  s.num("cluster_far_px", f.cluster_far_px, 0, 500);
  s.num("cluster_flow_tol_px", f.cluster_flow_tol_px, 0.01, 50);
  s.num("cluster_box_weight", f.cluster_box_weight, 0, 1);
  s.num("min_cluster_size", f.min_cluster_size, 1, 1000);
  s.flag("use_essential", f.use_essential);
  s.finish();
}

void read_gcs(Section s, GcsConfigFile& g) {
  s.text("udp", g.udp);
  if (!g.udp.empty()) {
    const std::size_t colon = g.udp.rfind(':');
    const std::string port = colon == std::string::npos ? "" : g.udp.substr(colon + 1);
    char* end = nullptr;
    const long p = port.empty() ? 0 : std::strtol(port.c_str(), &end, 10);
    if (colon == 0 || colon == std::string::npos || end == nullptr || *end != '\0' || p < 1 || p > 65535)
      s.error("udp", "'" + g.udp + "' is not HOST:PORT (e.g. 192.168.1.10:14550)");
  }
  s.num("camera_component_id", g.camera_component_id, 100, 105);
  s.text("params_file", g.params_file);
  s.num("tlog_max_mib", g.tlog_max_mib, 1, 4096);
  s.ints("allowed_sysids", g.allowed_sysids, 1, 255, hal::mavlink::CommandGateConfig::kMaxAllowed);
  s.flag("allow_broadcast", g.allow_broadcast);
  s.text("signing_key", g.signing_key);
  s.flag("require_signing", g.require_signing);
  s.num("signing_link_id", g.signing_link_id, 0, 255);
  if (!g.signing_key.empty()) {
    std::string err;
    if (!hal::mavlink::load_signing_key(g.signing_key, g.key, err)) s.error("signing_key", err);
  }
  s.finish();
}

}  // namespace

void apply_mount(AppConfig& cfg) {
  const Eigen::Matrix3f r_cb = algo::camera_mount_pitched_down(static_cast<float>(cfg.mount.pitch_down_deg * kDeg));
  // Extra roll about the optical axis and yaw about body z, applied body-side.
  const Eigen::Matrix3f yaw = Eigen::AngleAxisf(static_cast<float>(cfg.mount.yaw_deg * kDeg), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3f roll = Eigen::AngleAxisf(static_cast<float>(cfg.mount.roll_deg * kDeg), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  cfg.control.mount_r_cb = roll * r_cb * yaw.transpose();
  cfg.frontend.q_body_cam = Eigen::Quaternionf(cfg.control.mount_r_cb.transpose());
}

// The designated target's appearance model (algo/target).
void read_target(Section s, algo::target::TargetParams& t) {
  s.flag("enabled", t.enabled);
  s.num("min_score", t.min_score, -0.99, 0.99);
  s.num("reacquire_score", t.reacquire_score, -0.99, 0.99);
  s.num("template_px", t.model.template_px, 4, static_cast<double>(algo::target::kTemplateMaxPx));
  s.num("learn_rate", t.model.learn_rate, 0, 1);
  s.num("sigma_px", t.sigma_px, 0.01, 100);
  s.num("lost_timeout_s", t.lost_timeout_s, 0, 3600);
  s.finish();
  if (t.reacquire_score < t.min_score) s.error("reacquire_score", "must be at least min_score");
}

bool load_app_config(const std::string& path, AppConfig& cfg, std::vector<std::string>& errors) {
  const std::size_t before = errors.size();
  cfg.source_path = path;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      errors.push_back(path + ": cannot open or parse (is it YAML with a '%YAML:1.0' first line?)");
      return false;
    }
    const cv::FileNode root = fs.root();
    static const std::set<std::string> kSections{"camera", "mount", "fcu", "rangefinder", "control",
                                                 "selection", "tracker", "frontend", "stationary",
                                                 "realtime", "recorder", "gcs", "target"};
    std::set<std::string> seen;
    for (auto it = root.begin(); it != root.end(); ++it) {
      if (!kSections.count((*it).name())) errors.push_back((*it).name() + ": unknown section");
      // cv::FileStorage keeps both and a lookup returns one of them: the other would be ignored.
      else if (!seen.insert((*it).name()).second) errors.push_back((*it).name() + ": section given more than once");
    }
    read_camera(Section(root["camera"], "camera", errors), cfg.camera);
    {
      Section s(root["mount"], "mount", errors);
      s.num("pitch_down_deg", cfg.mount.pitch_down_deg, -90, 90);
      s.num("roll_deg", cfg.mount.roll_deg, -180, 180);
      s.num("yaw_deg", cfg.mount.yaw_deg, -180, 180);
      s.finish();
    }
    read_fcu(Section(root["fcu"], "fcu", errors), cfg.fcu);
    read_gcs(Section(root["gcs"], "gcs", errors), cfg.gcs);
    {
      Section s(root["rangefinder"], "rangefinder", errors);
      if (int i = s.choice("source", {"fcu", "tfmini"}); i >= 0) cfg.rangefinder.source = static_cast<RangefinderSource>(i);
      s.text("port", cfg.rangefinder.port);
      s.num("baud", cfg.rangefinder.baud, 1200, 3000000);
      s.finish();
    }
    read_control(Section(root["control"], "control", errors), cfg.control, cfg.auto_engage);
    {
      Section s(root["selection"], "selection", errors);
      if (int i = s.choice("policy", {"center", "user"}); i >= 0) cfg.select.policy = static_cast<algo::SelectPolicy>(i);
      s.flag("reid", cfg.select.reid_enabled);
      s.num("confirm_frames", cfg.select.confirm_frames, 1, 100);
      s.num("reid_min_score", cfg.select.reid_min_score, 0, 1);
      s.num("reid_timeout_s", cfg.select.reid_timeout_s, 0.1, 3600);
      s.num("coast_max_s", cfg.select.coast_max_s, 0, 10);
      s.finish();
    }
    read_tracker(Section(root["tracker"], "tracker", errors), cfg.tracker);
    read_target(Section(root["target"], "target", errors), cfg.target);
    read_frontend(Section(root["frontend"], "frontend", errors), cfg.frontend);
    {
      Section s(root["stationary"], "stationary", errors);
      algo::StationaryParams& st = cfg.stationary;
      s.flag("enabled", st.enabled);
      s.num("min_gap_s", st.min_gap_s, 0.01, 10);
      s.num("min_members", st.min_members, 1, static_cast<double>(algo::kStationaryMembers));
      s.num("alive_frac", st.alive_frac, 0.01, 1);
      s.num("box_margin", st.box_margin, 0, 10);
      s.num("max_speed", st.max_speed, 1e-3, 100);
      s.num("max_hold_s", st.max_hold_s, 0.1, 3600);
      s.finish();
    }
    {
      Section s(root["realtime"], "realtime", errors);
      s.num("fifo_priority", cfg.realtime.fifo_priority, 0, 99);
      s.flag("lock_memory", cfg.realtime.lock_memory);
      s.num("cpu", cfg.realtime.cpu, -1, 1023);
      s.finish();
    }
    {
      Section s(root["recorder"], "recorder", errors);
      RecorderConfigFile& r = cfg.recorder;
      s.flag("enabled", r.enabled);
      s.text("dir", r.dir);
      s.text("prefix", r.prefix);
      if (r.prefix.empty() || r.prefix.find('/') != std::string::npos || r.prefix.size() > 60)
        s.error("prefix", "must be 1..60 characters without '/'");
      s.num("max_file_mib", r.max_file_mib, 1, 4096);
      s.num("max_files", r.max_files, 1, 100000);
      s.num("ring_mib", r.ring_mib, 1, 1024);
      if ((r.ring_mib & (r.ring_mib - 1)) != 0) s.error("ring_mib", std::to_string(r.ring_mib) + " is not a power of two");
      s.num("frame_decimation", r.frame_decimation, 0, 1000);
      s.flag("frame_colour", r.frame_colour);
      s.flag("sync", r.sync);
      s.num("flush_kib", r.flush_kib, 16, 65536);
      s.num("flush_us", r.flush_us, 0, 100000);
      s.finish();
    }
  } catch (const cv::Exception& e) {
    errors.push_back(path + ": " + e.what());
  }
  apply_mount(cfg);
  if (errors.size() == before) check_cross_fields(cfg, errors);
  return errors.size() == before;
}

void check_cross_fields(const AppConfig& cfg, std::vector<std::string>& errors) {
  auto err = [&](const std::string& key, const std::string& what) { errors.push_back(key + ": " + what); };
  const auto& ft = cfg.frontend.features;
  if (ft.lk_window % 2 == 0) err("frontend.lk_window", std::to_string(ft.lk_window) + " must be odd");
  const int side = std::min(cfg.camera.width, cfg.camera.height) >> (ft.pyramid_levels - 1);
  if (side < ft.lk_window)
    err("frontend.pyramid_levels", std::to_string(ft.pyramid_levels) + " levels of a " + std::to_string(cfg.camera.width) +
                                       "x" + std::to_string(cfg.camera.height) + " image leave a coarsest level of " +
                                       std::to_string(side) + " px, smaller than frontend.lk_window " +
                                       std::to_string(ft.lk_window));
  if (ft.grid_cols * ft.grid_rows > static_cast<int>(algo::kMaxGridCells))
    err("frontend.grid_cols", "grid_cols x grid_rows = " + std::to_string(ft.grid_cols * ft.grid_rows) +
                                  " exceeds the compiled maximum of " + std::to_string(algo::kMaxGridCells) + " cells");
  if (ft.refresh_cells > ft.grid_cols * ft.grid_rows)
    err("frontend.refresh_cells", "more than the grid's grid_cols x grid_rows cells");
  const auto& c = cfg.control;
  if (!(c.position.height_min_m < c.height.height_sp_m))
    err("control.height_min_m", "must be below control.height_sp_m (" + std::to_string(c.height.height_sp_m) + ")");
  if (!(c.height.height_sp_m < c.height.range_max_m))
    err("control.height_sp_m", "must be below control.range_max_m (the rangefinder could not see the ground)");
  if (c.heading.speed_on_mps < c.heading.speed_off_mps)
    err("control.heading_speed_on_mps", "must be at least control.heading_speed_off_mps (hysteresis)");
  const auto& t = cfg.tracker;
  if (t.min_init_score > t.window_scans)
    err("tracker.min_init_score", "must not exceed tracker.window_scans (" + std::to_string(t.window_scans) + ")");
  if (t.early_stop_score < t.min_init_score || t.early_stop_score > t.window_scans)
    err("tracker.early_stop_score", "must lie in tracker.min_init_score .. tracker.window_scans");
  if (t.keep_inlier_ratio > t.good_inlier_ratio)
    err("tracker.keep_inlier_ratio", "must not exceed tracker.good_inlier_ratio");
  if (!supported_baud(cfg.rangefinder.baud))
    err("rangefinder.baud", std::to_string(cfg.rangefinder.baud) + " is not a supported baud rate");
}

void check_hardware_only(const std::string& path, std::vector<std::string>& errors) {
  // section -> keys ("*": every key of the section).
  static const std::vector<std::pair<std::string, std::set<std::string>>> kHardware{
      {"camera", {"*"}}, {"mount", {"*"}}, {"rangefinder", {"*"}}, {"fcu", {"port", "baud", "time_sync"}}};
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      errors.push_back(path + ": cannot open or parse");
      return;
    }
    const cv::FileNode root = fs.root();
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string sec = (*it).name();
      const auto hw = std::find_if(kHardware.begin(), kHardware.end(), [&](const auto& e) { return e.first == sec; });
      if (hw == kHardware.end()) {
        errors.push_back(sec + ": not a hardware section (only camera, mount, rangefinder and fcu.port/baud/time_sync "
                               "describe the simulated vehicle; behaviour comes from Kestrel's own YAML)");
        continue;
      }
      if (hw->second.count("*") || !(*it).isMap()) continue;
      for (auto k = (*it).begin(); k != (*it).end(); ++k) {
        if (!hw->second.count((*k).name())) errors.push_back(sec + "." + (*k).name() + ": not a hardware key");
      }
    }
  } catch (const cv::Exception& e) {
    errors.push_back(path + ": " + e.what());
  }
}

bool resolve_intrinsics(const AppConfig& cfg, algo::CameraIntrinsics& k, std::string& err) {
  if (cfg.intrinsics_override) {
    k = cfg.intrinsics;
    return true;
  }
  if (cfg.camera.calibration.empty()) {
    k = algo::intrinsics_from_hfov(cfg.camera.width, cfg.camera.height, cfg.camera.hfov_deg);
    return true;
  }
  if (!load_calibration(cfg.camera.calibration, k, err)) return false;
  return check_calibration_size(k, cfg.camera.width, cfg.camera.height, err);
}

}  // namespace kestrel::app
