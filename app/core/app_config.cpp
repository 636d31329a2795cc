#include "app/core/app_config.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <iterator>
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

// --- The tables of the sections Kestrel's application owns (algo modules keep theirs beside
// their parameter structs: kFollowParamTable, kTrackerParamTable, ...). ---
constexpr const char* kCameraSourceNames[] = {"v4l2", "y4m", nullptr};
constexpr const char* kPixelFormatNames[] = {"GREY", "YUYV", "NV12", nullptr};
constexpr const char* kStopModeNames[] = {"none", "loiter", "position", "altitude", nullptr};
constexpr const char* kRangefinderNames[] = {"fcu", "tfmini", nullptr};

constexpr rt::ParamDef kCameraTable[] = {
    rt::choice<CameraConfig>("source", [](CameraConfig& c) -> auto& { return c.source; }, kCameraSourceNames,
        "v4l2 | y4m (a YUV4MPEG2 file played as the camera, bench tests)"),
    rt::param<CameraConfig>("device", [](CameraConfig& c) -> auto& { return c.device; }, "V4L2 device, or the .y4m path"),
    rt::param<CameraConfig>("width", [](CameraConfig& c) -> auto& { return c.width; }, 16, 8192, "px", "image width"),
    rt::param<CameraConfig>("height", [](CameraConfig& c) -> auto& { return c.height; }, 16, 8192, "px", "image height"),
    rt::param<CameraConfig>("fps", [](CameraConfig& c) -> auto& { return c.fps; }, 1, 240, "1/s", "frame rate"),
    rt::choice<CameraConfig>("pixel_format", [](CameraConfig& c) -> auto& { return c.pixel_format; }, kPixelFormatNames,
        "GREY | YUYV | NV12 (the Y plane is used; chroma for re-identification)"),
    rt::param<CameraConfig>("calibration", [](CameraConfig& c) -> auto& { return c.calibration; },
        "OpenCV or ROS calibration YAML (camera_matrix, distortion_coefficients, image size); empty: a pinhole from hfov_deg"),
    rt::param<CameraConfig>("hfov_deg", [](CameraConfig& c) -> auto& { return c.hfov_deg; }, 10, 170, "deg",
        "horizontal field of view when there is no calibration"),
};
constexpr rt::ParamDef kMountTable[] = {
    rt::param<MountConfig>("pitch_down_deg", [](MountConfig& m) -> auto& { return m.pitch_down_deg; }, -90, 90, "deg",
        "camera looking forward, pitched down from the body x axis"),
    rt::param<MountConfig>("roll_deg", [](MountConfig& m) -> auto& { return m.roll_deg; }, -180, 180, "deg",
        "roll about the optical axis"),
    rt::param<MountConfig>("yaw_deg", [](MountConfig& m) -> auto& { return m.yaw_deg; }, -180, 180, "deg",
        "yaw about the body z axis"),
};
constexpr rt::ParamDef kFcuTable[] = {
    rt::param<FcuConfigFile>("port", [](FcuConfigFile& f) -> auto& { return f.port; },
        "UART wired to the autopilot's TELEM port (MAVLink 2)"),
    rt::param<FcuConfigFile>("baud", [](FcuConfigFile& f) -> auto& { return f.baud; }, 9600, 2000000, "bit/s",
        "a standard rate (57600, 115200, 921600, ...)"),
    rt::param<FcuConfigFile>("system_id", [](FcuConfigFile& f) -> auto& { return f.system_id; }, 0, 255, "",
        "the autopilot's system id; 0: adopt the first autopilot HEARTBEAT on this link, then never switch"),
    rt::param<FcuConfigFile>("dry_run", [](FcuConfigFile& f) -> auto& { return f.dry_run; },
        "telemetry only, never a setpoint (also --dry-run)"),
    rt::param<FcuConfigFile>("allow_mode_switch", [](FcuConfigFile& f) -> auto& { return f.allow_mode_switch; },
        "may request OFFBOARD (PX4) / GUIDED (ArduPilot)"),
    rt::param<FcuConfigFile>("allow_arm", [](FcuConfigFile& f) -> auto& { return f.allow_arm; }, "may arm"),
    rt::choice<FcuConfigFile>("on_stop_mode", [](FcuConfigFile& f) -> auto& { return f.on_stop_mode; }, kStopModeNames,
        "when following stops in OFFBOARD/GUIDED, switch to (with allow_mode_switch): none | loiter (AUTO.LOITER, LOITER) | position (POSCTL, POSHOLD) | altitude (ALTCTL, ALT_HOLD); until then the hold setpoint streams"),
    rt::param<FcuConfigFile>("time_sync", [](FcuConfigFile& f) -> auto& { return f.time_sync; },
        "stamp telemetry with the autopilot's own sample times mapped onto the companion clock (hal/mavlink/fcu_clock_sync.h), not the time the bytes were read"),
    rt::param<FcuConfigFile>("tlog", [](FcuConfigFile& f) -> auto& { return f.tlog; },
        ".tlog telemetry log path (QGroundControl and MAVProxy read it): each run writes DIR/NAME-YYYYMMDD-HHMMSS.tlog; empty: off"),
};
constexpr rt::ParamDef kGcsTable[] = {
    rt::param<GcsConfigFile>("udp", [](GcsConfigFile& g) -> auto& { return g.udp; },
        "\"HOST:PORT\" of a ground station over UDP (QGroundControl: port 14550), accepted only from it; empty: the FCU's UART only"),
    rt::param<GcsConfigFile>("camera_component_id", [](GcsConfigFile& g) -> auto& { return g.camera_component_id; }, 100, 105, "",
        "MAVLink component id of Kestrel's camera (QGroundControl's tracking UI)"),
    rt::param<GcsConfigFile>("params_file", [](GcsConfigFile& g) -> auto& { return g.params_file; },
        "file the parameters set over MAVLink (PARAM_SET) are kept in; empty: not kept"),
    rt::param<GcsConfigFile>("tlog_max_mib", [](GcsConfigFile& g) -> auto& { return g.tlog_max_mib; }, 1, 4096, "MiB",
        ".tlog rotation size"),
    rt::param<GcsConfigFile>("allowed_sysids", [](GcsConfigFile& g) -> auto& { return g.allowed_sysids; }, 1, 255, "",
        "system ids whose commands are obeyed; []: the pinned autopilot's and 255"),
    rt::param<GcsConfigFile>("allow_broadcast", [](GcsConfigFile& g) -> auto& { return g.allow_broadcast; },
        "obey commands addressed to every system (target_system 0)"),
    rt::param<GcsConfigFile>("signing_key", [](GcsConfigFile& g) -> auto& { return g.signing_key; },
        "MAVLink 2 signing key file (mode 0600: 64 hex digits or a passphrase); empty: no signing"),
    rt::param<GcsConfigFile>("require_signing", [](GcsConfigFile& g) -> auto& { return g.require_signing; },
        "with a key: refuse unsigned frames (RADIO_STATUS exempt)"),
    rt::param<GcsConfigFile>("signing_link_id", [](GcsConfigFile& g) -> auto& { return g.signing_link_id; }, 0, 255, "",
        "link id written into Kestrel's signatures"),
};
constexpr rt::ParamDef kRangefinderTable[] = {
    rt::choice<RangefinderConfig>("source", [](RangefinderConfig& r) -> auto& { return r.source; }, kRangefinderNames,
        "fcu: DISTANCE_SENSOR (downward) from the autopilot | tfmini: a serial TFmini"),
    rt::param<RangefinderConfig>("port", [](RangefinderConfig& r) -> auto& { return r.port; }, "tfmini: serial port"),
    rt::param<RangefinderConfig>("baud", [](RangefinderConfig& r) -> auto& { return r.baud; }, 9600, 2000000, "bit/s",
        "tfmini: a standard rate"),
};
constexpr rt::ParamDef kAppControlTable[] = {
    rt::param<AppConfig>("auto_engage", [](AppConfig& c) -> auto& { return c.auto_engage; },
        "follow as soon as a target is selected (else: ground command MAV_CMD_USER_1 or a camera track command)"),
};
constexpr rt::ParamDef kRealtimeTable[] = {
    rt::param<RealtimeConfig>("fifo_priority", [](RealtimeConfig& r) -> auto& { return r.fifo_priority; }, 0, 99, "",
        "1..99: SCHED_FIFO (needs CAP_SYS_NICE); 0: normal scheduling"),
    rt::param<RealtimeConfig>("lock_memory", [](RealtimeConfig& r) -> auto& { return r.lock_memory; },
        "mlockall (needs CAP_IPC_LOCK)"),
    rt::param<RealtimeConfig>("cpu", [](RealtimeConfig& r) -> auto& { return r.cpu; }, -1, 1023, "", "pin to this CPU; -1: any"),
};
constexpr rt::ParamDef kRecorderTable[] = {
    rt::param<RecorderConfigFile>("enabled", [](RecorderConfigFile& r) -> auto& { return r.enabled; },
        "flight recorder: every HAL input and the key outputs into DIR/PREFIX_NNNNNN.klog (kestrel-replay --log replays it; also kestrel --record DIR)"),
    rt::param<RecorderConfigFile>("dir", [](RecorderConfigFile& r) -> auto& { return r.dir; }, "folder of the flight logs"),
    rt::param<RecorderConfigFile>("prefix", [](RecorderConfigFile& r) -> auto& { return r.prefix; },
        "file name prefix (1..60 characters, no '/')"),
    rt::param<RecorderConfigFile>("max_file_mib", [](RecorderConfigFile& r) -> auto& { return r.max_file_mib; }, 1, 4096, "MiB",
        "rotation: a new file beyond this size"),
    rt::param<RecorderConfigFile>("max_files", [](RecorderConfigFile& r) -> auto& { return r.max_files; }, 1, 100000, "",
        "files kept (the oldest are deleted)"),
    rt::param<RecorderConfigFile>("ring_mib", [](RecorderConfigFile& r) -> auto& { return r.ring_mib; }, 1, 1024, "MiB",
        "producer -> writer ring, a power of two, allocated at init"),
    rt::param<RecorderConfigFile>("frame_decimation", [](RecorderConfigFile& r) -> auto& { return r.frame_decimation; }, 0, 1000, "",
        "store every Nth frame (1: all, needed for an exact replay; 0: none)"),
    rt::param<RecorderConfigFile>("frame_colour", [](RecorderConfigFile& r) -> auto& { return r.frame_colour; },
        "store chroma too (forced on when selection.reid is on, for an exact replay)"),
    rt::param<RecorderConfigFile>("sync", [](RecorderConfigFile& r) -> auto& { return r.sync; },
        "fdatasync after each flush: flushed records survive power loss"),
    rt::param<RecorderConfigFile>("flush_kib", [](RecorderConfigFile& r) -> auto& { return r.flush_kib; }, 16, 65536, "KiB",
        "bytes the writer writes per flush"),
    rt::param<RecorderConfigFile>("flush_us", [](RecorderConfigFile& r) -> auto& { return r.flush_us; }, 0, 100000, "us",
        "without sync: time per flush (checked every 128 KiB); 0: bytes only"),
};

#define KESTREL_SECTION(name, doc, table, member) \
  rt::ParamSection<AppConfig> { name, doc, table, [](AppConfig& c) -> void* { return &c.member; } }

const rt::ParamSection<AppConfig> kSections[] = {
    KESTREL_SECTION("camera", "the camera (hardware)", kCameraTable, camera),
    KESTREL_SECTION("mount", "the camera mount (hardware)", kMountTable, mount),
    KESTREL_SECTION("fcu", "the autopilot link", kFcuTable, fcu),
    KESTREL_SECTION("gcs", "the ground station: UDP link, camera component, who may command, MAVLink 2 signing", kGcsTable, gcs),
    KESTREL_SECTION("rangefinder", "height above ground (hardware)", kRangefinderTable, rangefinder),
    KESTREL_SECTION("control", "the following controller (algo/control/follow_params.h)", algo::kFollowParamTable, control),
    rt::ParamSection<AppConfig>{"control", "", kAppControlTable, [](AppConfig& c) -> void* { return &c; }},
    KESTREL_SECTION("selection", "which track is followed (algo/select)", algo::kSelectParamTable, select),
    KESTREL_SECTION("tracker", "the R-RANSAC multiple-target tracker (algo/mtt/tracker_params.h)", algo::mtt::kTrackerParamTable, tracker),
    KESTREL_SECTION("frontend", "KLT features, homography and essential matrix, moving/static segmentation, measurements (algo/frontend)", algo::kFrontendParamTable, frontend),
    KESTREL_SECTION("stationary", "a followed target that stops (algo/stationary)", algo::kStationaryParamTable, stationary),
    KESTREL_SECTION("target", "the designated target's appearance model (algo/target)", algo::target::kTargetParamTable, target),
    KESTREL_SECTION("realtime", "scheduling of the process", kRealtimeTable, realtime),
    KESTREL_SECTION("recorder", "the flight recorder (hal/flightlog)", kRecorderTable, recorder),
};
#undef KESTREL_SECTION

std::string fmt(double d) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", d);
  return b;
}

// Reads one YAML value into the field `d` names; an error names the key.
void read_value(const rt::ParamDef& d, const cv::FileNode& k, void* obj, const std::string& name,
                std::vector<std::string>& errors) {
  auto err = [&](const std::string& what) { errors.push_back(name + ": " + what); };
  auto in_range = [&](double x) { return std::isfinite(x) && x >= d.min && x <= d.max; };
  auto range = [&] { return fmt(d.min) + " .. " + fmt(d.max); };
  switch (d.kind) {
    case rt::ParamKind::kReal:
    case rt::ParamKind::kInt: {
      if (!k.isReal() && !k.isInt()) return err("must be a number");
      const double x = static_cast<double>(k);
      if (!in_range(x)) return err(fmt(x) + " is outside " + range());
      if (d.kind == rt::ParamKind::kInt && x != std::floor(x)) return err("must be an integer");
      return rt::set_number(d, obj, x);
    }
    case rt::ParamKind::kBool: {
      if (k.isInt() && (static_cast<int>(k) == 0 || static_cast<int>(k) == 1)) return rt::set_number(d, obj, static_cast<int>(k));
      const std::string s = k.isString() ? static_cast<std::string>(k) : std::string();
      if (s == "true" || s == "yes" || s == "on") return rt::set_number(d, obj, 1);
      if (s == "false" || s == "no" || s == "off") return rt::set_number(d, obj, 0);
      return err("must be true or false");
    }
    case rt::ParamKind::kChoice:
    case rt::ParamKind::kText: {
      if (!k.isString()) return err(d.choices ? "must be one of " + choice_list(d) : std::string("must be a string"));
      const std::string s = static_cast<std::string>(k);
      if (d.choices != nullptr) {
        int i = 0;
        while (d.choices[i] != nullptr && s != d.choices[i]) ++i;
        if (d.choices[i] == nullptr) return err("'" + s + "' is not one of " + choice_list(d));
        if (d.kind == rt::ParamKind::kChoice) return rt::set_number(d, obj, i);
      }
      *static_cast<std::string*>(d.ref(obj)) = s;
      return;
    }
    case rt::ParamKind::kReal2: {
      if (!k.isSeq() || k.size() != 2) return err("must be a list of two numbers [x, y]");
      float out[2];
      for (int i = 0; i < 2; ++i) {
        const cv::FileNode e = k[i];
        if (!e.isReal() && !e.isInt()) return err("must be a list of two numbers [x, y]");
        const double x = static_cast<double>(e);
        if (!in_range(x)) return err("element outside " + range());
        out[i] = static_cast<float>(x);
      }
      std::copy(out, out + 2, static_cast<float*>(d.ref(obj)));
      return;
    }
    case rt::ParamKind::kIntList: {
      if (!k.isSeq()) return err("must be a list of integers");
      std::vector<int> out;
      for (std::size_t i = 0; i < k.size(); ++i) {
        const cv::FileNode e = k[static_cast<int>(i)];
        const double x = e.isInt() || e.isReal() ? static_cast<double>(e) : std::nan("");
        if (!in_range(x) || x != std::floor(x)) return err("elements must be integers in " + range());
        out.push_back(static_cast<int>(x));
      }
      *static_cast<std::vector<int>*>(d.ref(obj)) = out;
      return;
    }
  }
}

bool supported_baud(int baud) {
  static const std::set<int> kBauds{9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1500000, 2000000};
  return kBauds.count(baud) != 0;
}

// Rules on values that a range cannot say (checked even when other keys failed; a refused value
// is put back to its default, as a key out of range is never taken).
void check_values(AppConfig& cfg, std::vector<std::string>& errors) {
  auto err = [&](const std::string& key, const std::string& what) { errors.push_back(key + ": " + what); };
  if (!supported_baud(cfg.fcu.baud)) {
    err("fcu.baud", std::to_string(cfg.fcu.baud) + " is not a supported baud rate (9600 .. 2000000, e.g. 57600, 115200, 921600)");
    cfg.fcu.baud = FcuConfigFile{}.baud;
  }
  if (!supported_baud(cfg.rangefinder.baud)) {
    err("rangefinder.baud", std::to_string(cfg.rangefinder.baud) + " is not a supported baud rate");
    cfg.rangefinder.baud = RangefinderConfig{}.baud;
  }
  if (cfg.target.reacquire_score < cfg.target.min_score)
    err("target.reacquire_score", "must be at least min_score (target.min_score)");
  const std::string& udp = cfg.gcs.udp;
  if (!udp.empty()) {
    const std::size_t colon = udp.rfind(':');
    const std::string port = colon == std::string::npos ? "" : udp.substr(colon + 1);
    char* end = nullptr;
    const long p = port.empty() ? 0 : std::strtol(port.c_str(), &end, 10);
    if (colon == 0 || colon == std::string::npos || end == nullptr || *end != '\0' || p < 1 || p > 65535)
      err("gcs.udp", "'" + udp + "' is not HOST:PORT (e.g. 192.168.1.10:14550)");
  }
  if (cfg.gcs.allowed_sysids.size() > hal::mavlink::CommandGateConfig::kMaxAllowed)
    err("gcs.allowed_sysids", "must be a list of at most " + std::to_string(hal::mavlink::CommandGateConfig::kMaxAllowed) + " integers");
  const RecorderConfigFile& r = cfg.recorder;
  if (r.prefix.empty() || r.prefix.find('/') != std::string::npos || r.prefix.size() > 60)
    err("recorder.prefix", "must be 1..60 characters without '/'");
  if ((r.ring_mib & (r.ring_mib - 1)) != 0) err("recorder.ring_mib", std::to_string(r.ring_mib) + " is not a power of two");
}

}  // namespace

std::span<const rt::ParamSection<AppConfig>> config_sections() { return kSections; }

std::string choice_list(const rt::ParamDef& d) {
  std::string all;
  for (int i = 0; d.choices != nullptr && d.choices[i] != nullptr; ++i) all += (i ? " | " : "") + std::string(d.choices[i]);
  return all;
}

void apply_mount(AppConfig& cfg) {
  const Eigen::Matrix3f r_cb = algo::camera_mount_pitched_down(static_cast<float>(cfg.mount.pitch_down_deg * kDeg));
  // Extra roll about the optical axis and yaw about body z, applied body-side.
  const Eigen::Matrix3f yaw = Eigen::AngleAxisf(static_cast<float>(cfg.mount.yaw_deg * kDeg), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3f roll = Eigen::AngleAxisf(static_cast<float>(cfg.mount.roll_deg * kDeg), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  cfg.control.mount_r_cb = roll * r_cb * yaw.transpose();
  cfg.frontend.q_body_cam = Eigen::Quaternionf(cfg.control.mount_r_cb.transpose());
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
    std::set<std::string> seen;
    for (auto it = root.begin(); it != root.end(); ++it) {
      const cv::FileNode sec = *it;
      const std::string name = sec.name();
      bool known = false;
      for (const auto& s : kSections) known = known || name == s.name;
      if (!known) {
        errors.push_back(name + ": unknown section");
        continue;
      }
      // cv::FileStorage keeps both and a lookup returns one of them: the other would be ignored.
      if (!seen.insert(name).second) {
        errors.push_back(name + ": section given more than once");
        continue;
      }
      if (sec.empty() || sec.isNone()) continue;
      if (!sec.isMap()) {
        errors.push_back(name + ": must be a mapping of keys");
        continue;
      }
      std::set<std::string> keys;
      for (auto k = sec.begin(); k != sec.end(); ++k) {
        const std::string key = (*k).name();
        const std::string full = name + "." + key;
        if (!keys.insert(key).second) {
          errors.push_back(full + ": given more than once");
          continue;
        }
        const rt::ParamDef* def = nullptr;
        void* obj = nullptr;
        for (const auto& s : kSections) {
          if (name != s.name || def != nullptr) continue;
          def = rt::find_param(s.defs, key.c_str());
          if (def != nullptr) obj = s.params(cfg);
        }
        if (def == nullptr) errors.push_back(full + ": unknown key");
        else read_value(*def, *k, obj, full, errors);
      }
    }
  } catch (const cv::Exception& e) {
    errors.push_back(path + ": " + e.what());
  }
  check_values(cfg, errors);
  if (!cfg.gcs.signing_key.empty()) {
    std::string err;
    if (!hal::mavlink::load_signing_key(cfg.gcs.signing_key, cfg.gcs.key, err)) errors.push_back("gcs.signing_key: " + err);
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


// A value as YAML writes it: reals with a decimal point, text quoted when YAML needs it.
std::string format_value(const rt::ParamDef& d, void* obj) {
  char b[64];
  switch (d.kind) {
    case rt::ParamKind::kReal: {
      const double x = rt::get_number(d, obj);
      const auto r = d.storage == rt::ParamStorage::kF32 ? std::to_chars(b, b + sizeof b, static_cast<float>(x))
                                                          : std::to_chars(b, b + sizeof b, x);
      std::string s(b, r.ptr);
      if (s.find_first_of(".e") == std::string::npos) s += ".0";
      return s;
    }
    case rt::ParamKind::kInt: {
      std::snprintf(b, sizeof b, "%.0f", rt::get_number(d, obj));
      return b;
    }
    case rt::ParamKind::kBool: return rt::get_number(d, obj) != 0 ? "true" : "false";
    case rt::ParamKind::kChoice: return d.choices[static_cast<int>(rt::get_number(d, obj))];
    case rt::ParamKind::kText: {
      const std::string& s = *static_cast<std::string*>(d.ref(obj));
      if (s.empty() || s.find_first_of(":#'\" ") != std::string::npos) return "\"" + s + "\"";
      return s;
    }
    case rt::ParamKind::kReal2: {
      const float* v = static_cast<float*>(d.ref(obj));
      std::string s = "[";
      for (int i = 0; i < 2; ++i) {
        const auto r = std::to_chars(b, b + sizeof b, v[i]);
        std::string e(b, r.ptr);
        if (e.find_first_of(".e") == std::string::npos) e += ".0";
        s += (i ? ", " : "") + e;
      }
      return s + "]";
    }
    case rt::ParamKind::kIntList: {
      std::string s = "[";
      const auto& v = *static_cast<std::vector<int>*>(d.ref(obj));
      for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
      return s + "]";
    }
  }
  return "";
}

namespace {

std::string range_text(const rt::ParamDef& d) {
  switch (d.kind) {
    case rt::ParamKind::kReal:
    case rt::ParamKind::kInt:
    case rt::ParamKind::kReal2:
    case rt::ParamKind::kIntList: return fmt(d.min) + " .. " + fmt(d.max);
    case rt::ParamKind::kChoice:
    case rt::ParamKind::kText: return d.choices ? choice_list(d) : "";
    case rt::ParamKind::kBool: return "true | false";
  }
  return "";
}

// Word-wraps `text` into '# ' comment lines indented by `indent`.
void comment(std::string& out, const std::string& indent, const std::string& text) {
  constexpr std::size_t kWidth = 100;
  std::size_t i = 0;
  while (i < text.size()) {
    std::size_t n = text.size() - i;
    const std::size_t room = kWidth - indent.size() - 2;
    if (n > room) {
      n = text.rfind(' ', i + room) - i;
      if (n == 0 || n > room) n = room;
    }
    out += indent + "# " + text.substr(i, n) + "\n";
    i += n;
    while (i < text.size() && text[i] == ' ') ++i;
  }
}

}  // namespace

std::string config_yaml() {
  AppConfig defaults;
  std::string out =
      "%YAML:1.0\n---\n"
      "# Kestrel configuration. Every key is optional; the value shown is the default (the compiled-in\n"
      "# defaults: this file is written by `kestrel --print-config`, from the parameter tables).\n"
      "# Comments stand on their own lines (OpenCV's YAML reader keeps a trailing '# ...' as part of\n"
      "# a plain value). Check a file without flying:  kestrel --config kestrel.yaml --check-config\n";
  for (std::size_t i = 0; i < std::size(kSections); ++i) {
    const auto& s = kSections[i];
    if (i == 0 || std::string(kSections[i - 1].name) != s.name) {
      out += "\n";
      comment(out, "", s.doc);
      out += std::string(s.name) + ":\n";
    }
    for (const rt::ParamDef& d : s.defs) {
      std::string c = d.doc;
      const std::string r = d.kind == rt::ParamKind::kChoice || d.kind == rt::ParamKind::kBool || d.kind == rt::ParamKind::kText
                                ? std::string()
                                : range_text(d);
      if (!r.empty() || d.unit[0] != '\0') c += " [" + std::string(d.unit) + (d.unit[0] && !r.empty() ? ", " : "") + r + "]";
      comment(out, "  ", c);
      out += "  " + std::string(d.key) + ": " + format_value(d, s.params(defaults)) + "\n";
    }
  }
  return out;
}

std::string config_reference_markdown() {
  AppConfig defaults;
  std::string out;
  for (std::size_t i = 0; i < std::size(kSections); ++i) {
    const auto& s = kSections[i];
    if (i == 0 || std::string(kSections[i - 1].name) != s.name) {
      out += std::string(i ? "\n" : "") + "**`" + s.name + "`** " + s.doc + "\n\n";
      out += "| key | default | range | unit | meaning |\n|---|---|---|---|---|\n";
    }
    for (const rt::ParamDef& d : s.defs) {
      std::string r = range_text(d);
      for (std::size_t p = r.find('|'); p != std::string::npos; p = r.find('|', p + 2)) r.replace(p, 1, "\\|");
      std::string doc = d.doc;
      for (std::size_t p = doc.find('|'); p != std::string::npos; p = doc.find('|', p + 2)) doc.replace(p, 1, "\\|");
      out += "| `" + std::string(d.key) + "` | `" + format_value(d, s.params(defaults)) + "` | " + r + " | " + d.unit +
             " | " + doc + " |\n";
    }
  }
  return out;
}

std::size_t config_key_count() {
  std::size_t n = 0;
  for (const auto& s : kSections) n += s.defs.size();
  return n;
}

}  // namespace kestrel::app
