// Kestrel's one YAML configuration, read at init with cv::FileStorage. Every key is a row of a
// parameter table (rtos_shim/containers/param_table.h): the algo modules' tables stand beside their
// parameter structs (kFollowParamTable in algo/control/follow_params.h, ...), the application's
// sections (camera, mount, fcu, gcs, rangefinder, realtime, recorder) in app_config.cpp. The
// tables give the reader its keys and ranges, and make app/kestrel/kestrel.example.yaml and the
// README's key reference. Every key is optional (defaults are the struct initialisers); an
// unknown key, a value of the wrong type or out of range is an error that names the key
// ("fcu.baud: 12345 is not a supported baud rate"). Errors are collected, not thrown:
// load_app_config() returns them all at once.
#pragma once
#include <string>
#include <vector>

#include "algo/camera/camera_model.h"
#include "algo/control/follow_params.h"
#include "algo/frontend/frontend.h"
#include "algo/mtt/tracker_params.h"
#include "algo/select/track_selector.h"
#include "algo/stationary/stationary_check.h"
#include "algo/target/designated_target.h"
#include "hal/mavlink/mode_manager.h"
#include "hal/mavlink/signing.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::app {

enum class CameraSource { kV4l2, kY4m };
enum class RangefinderSource { kFcu, kTfmini };

struct CameraConfig {
  CameraSource source = CameraSource::kV4l2;
  std::string device = "/dev/video0";
  int width = 640, height = 480;
  double fps = 30;
  std::string pixel_format = "YUYV";  // GREY | YUYV | NV12
  std::string calibration;            // OpenCV calibration file; empty: hfov_deg pinhole
  double hfov_deg = 70;
};

struct MountConfig {
  double pitch_down_deg = 45, roll_deg = 0, yaw_deg = 0;
};

struct FcuConfigFile {
  std::string port = "/dev/ttyAMA0";
  int baud = 921600;
  int system_id = 0;  // 0: adopt the autopilot's
  bool dry_run = false;
  bool allow_mode_switch = false;
  bool allow_arm = false;
  // Mode requested when following stops while the autopilot is in OFFBOARD/GUIDED (with
  // allow_mode_switch); until it is confirmed, or without one, the hold keeps streaming.
  hal::mavlink::StopMode on_stop_mode = hal::mavlink::StopMode::kLoiter;
  bool time_sync = true;  // stamp telemetry with the FCU's sample times (FcuClockSync)
  std::string tlog;  // empty: no telemetry log
};

// The ground-station side: a UDP endpoint besides the FCU's UART, Kestrel's camera component
// (QGroundControl's tracking UI), the tuned-parameter file, .tlog rotation; who may command
// Kestrel and MAVLink 2 signing (hal/mavlink/command_gate.h, signing.h).
struct GcsConfigFile {
  std::string udp;                // "HOST:PORT" (IPv4) of a ground station; empty: none
  int camera_component_id = 100;  // MAV_COMP_ID_CAMERA .. CAMERA6 (100..105)
  std::string params_file;        // PARAM_SET values persisted here; empty: not persisted
  int tlog_max_mib = 64;          // .tlog rotation: a new file when this size is reached
  std::vector<int> allowed_sysids;  // empty: the pinned autopilot's system id and 255
  bool allow_broadcast = false;     // obey commands addressed to target_system 0
  std::string signing_key;          // key file (0600; 64 hex digits or a passphrase); empty: no signing
  bool require_signing = true;      // with a key: refuse unsigned frames (RADIO_STATUS exempt)
  int signing_link_id = 0;          // link id in Kestrel's signatures
  hal::mavlink::SigningKey key;     // read from signing_key by load_app_config
};

struct RangefinderConfig {
  RangefinderSource source = RangefinderSource::kFcu;
  std::string port = "/dev/ttyS0";
  int baud = 115200;
};

struct RealtimeConfig {
  int fifo_priority = 0;
  bool lock_memory = false;
  int cpu = -1;
};

// Flight recorder (Application wraps its HAL in the recording decorators when enabled; the
// recorder task flushes at most flush_kib per run). Exact replay needs frame_decimation = 1.
struct RecorderConfigFile {
  bool enabled = false;
  std::string dir = "flightlog";
  std::string prefix = "flight";
  int max_file_mib = 64;        // rotation: a new file when the current one would exceed this
  int max_files = 8;            // oldest files beyond this are deleted
  int ring_mib = 16;            // producer -> recorder task ring (power of two, allocated at init)
  int frame_decimation = 1;     // store every Nth frame (1 = all, exact replay; 0 = none)
  bool frame_colour = false;    // store chroma planes too (forced on when selection.reid is on)
  bool sync = true;             // fdatasync after each flush (crash safety of flushed records)
  int flush_kib = 1024;         // bytes the recorder task writes per run (10 Hz) ...
  int flush_us = 800;           // ... and, without sync, time per run (checked every 128 KiB; 0: bytes only)
};

struct AppConfig {
  CameraConfig camera;
  MountConfig mount;
  FcuConfigFile fcu;
  GcsConfigFile gcs;
  RangefinderConfig rangefinder;
  algo::FollowParams control{};
  algo::SelectParams select{};
  bool auto_engage = false;  // control.auto_engage: follow as soon as a target is selected (sim)
  algo::mtt::TrackerParams tracker{};
  algo::FrontendParams frontend{};
  algo::StationaryParams stationary{};
  algo::target::TargetParams target{};
  RealtimeConfig realtime;
  RecorderConfigFile recorder;
  std::string source_path;  // the file it was read from
  // Intrinsics given directly (log replay: the recorded run's resolved camera model); when set,
  // resolve_intrinsics() returns them instead of reading camera.calibration / hfov_deg.
  bool intrinsics_override = false;
  algo::CameraIntrinsics intrinsics{};
};

// The YAML sections in file order, each bound to its module's parameter table (a section may
// take keys from more than one table: `control` holds auto_engage besides the controller's).
std::span<const rt::ParamSection<AppConfig>> config_sections();
// "a | b | c" of a choice key.
std::string choice_list(const rt::ParamDef& d);
// The example YAML (every key, its default, unit, range and meaning), made from the tables:
// app/kestrel/kestrel.example.yaml is this text (`kestrel --print-config`; tests/app checks it).
std::string config_yaml();
// The README's key reference (markdown tables), made from the same tables (`kestrel --print-params`).
std::string config_reference_markdown();
std::size_t config_key_count();
// A key's value as the example YAML writes it (obj: the struct its section binds).
std::string format_value(const rt::ParamDef& d, void* obj);

// Reads `path` into `cfg` (which holds the defaults on entry). Returns false and one message
// per problem in `errors`. Calibration files named in it are not read here.
bool load_app_config(const std::string& path, AppConfig& cfg, std::vector<std::string>& errors);

// Rules between keys (load_app_config applies them once every key is valid): odd LK window, a
// pyramid whose coarsest level still holds it, height floor below the setpoint, hysteresis,
// tracker scores within its window, ... Each error names the key.
void check_cross_fields(const AppConfig& cfg, std::vector<std::string>& errors);

// A simulated or replayed vehicle's own file (a kestrel-sim scenario's app_config) may describe
// the hardware only: camera, mount, rangefinder and the FCU's serial link. Adds one error per
// key outside that set (a front-end, tracker, selection or controller behaviour key).
void check_hardware_only(const std::string& path, std::vector<std::string>& errors);

// Applies the mount to the modules that need it (controller's body->camera rotation, front
// end's camera->body attitude prior). Called by load_app_config and by code that builds an
// AppConfig by hand.
void apply_mount(AppConfig& cfg);

// The camera intrinsics the config asks for: the calibration file, or a pinhole from hfov_deg.
bool resolve_intrinsics(const AppConfig& cfg, algo::CameraIntrinsics& k, std::string& err);

}  // namespace kestrel::app
