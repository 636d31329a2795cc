// Interop helper for tests/interop/run_interop.sh (not a unit test by itself).
//   interop_tool encode  -> one line per frame: "<MSG_NAME> <hex frame> <json of field values>"
//                           (seeded random values, incl. zeros for truncation and NaN floats)
//   interop_tool decode  <- lines "<hex frame>" on stdin; prints one line per input line:
//                           "<MSG_NAME> <seq> <sysid> <compid> <json>" or "REJECT <hex>"
//   interop_tool sign <key file> <unix ms> <link id>
//                        -> signed frames, one per line: "<MSG_NAME> <hex frame>"
//   interop_tool verify <key file>
//                        <- lines "<hex frame>"; prints "VALID <MSG_NAME>" or "INVALID <reason>"
//                           (one SigningContext for all lines: replays are refused)
// Field names are common.xml's (snake_case). Fields are enumerated here by hand, independently
// of the packing code, so the node-mavlink comparison checks Kestrel's wire layout.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <random>
#include <string>

#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/messages_gcs.h"
#include "hal/mavlink/parser.h"
#include "hal/mavlink/signing.h"

using namespace kestrel::hal::mavlink;

namespace {

template <typename V> void fields(Heartbeat& m, V&& v) {
  v("custom_mode", m.custom_mode); v("type", m.type); v("autopilot", m.autopilot);
  v("base_mode", m.base_mode); v("system_status", m.system_status);
  v("mavlink_version", m.mavlink_version);
}
template <typename V> void fields(SetMode& m, V&& v) {
  v("custom_mode", m.custom_mode); v("target_system", m.target_system); v("base_mode", m.base_mode);
}
template <typename V> void fields(AttitudeMsg& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("roll", m.roll); v("pitch", m.pitch); v("yaw", m.yaw);
  v("rollspeed", m.rollspeed); v("pitchspeed", m.pitchspeed); v("yawspeed", m.yawspeed);
}
template <typename V> void fields(AttitudeQuaternion& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("q1", m.q1); v("q2", m.q2); v("q3", m.q3); v("q4", m.q4);
  v("rollspeed", m.rollspeed); v("pitchspeed", m.pitchspeed); v("yawspeed", m.yawspeed);
  v("repr_offset_q", m.repr_offset_q);
}
template <typename V> void fields(LocalPositionNed& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("x", m.x); v("y", m.y); v("z", m.z);
  v("vx", m.vx); v("vy", m.vy); v("vz", m.vz);
}
template <typename V> void fields(CommandLong& m, V&& v) {
  v("param1", m.param1); v("param2", m.param2); v("param3", m.param3); v("param4", m.param4);
  v("param5", m.param5); v("param6", m.param6); v("param7", m.param7); v("command", m.command);
  v("target_system", m.target_system); v("target_component", m.target_component);
  v("confirmation", m.confirmation);
}
template <typename V> void fields(CommandAck& m, V&& v) {
  v("command", m.command); v("result", m.result); v("progress", m.progress);
  v("result_param2", m.result_param2); v("target_system", m.target_system);
  v("target_component", m.target_component);
}
template <typename M, typename V> void target_fields(M& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("x", m.x); v("y", m.y); v("z", m.z); v("vx", m.vx);
  v("vy", m.vy); v("vz", m.vz); v("afx", m.afx); v("afy", m.afy); v("afz", m.afz);
  v("yaw", m.yaw); v("yaw_rate", m.yaw_rate); v("type_mask", m.type_mask);
}
template <typename V> void fields(SetPositionTargetLocalNed& m, V&& v) {
  target_fields(m, v); v("target_system", m.target_system);
  v("target_component", m.target_component); v("coordinate_frame", m.coordinate_frame);
}
template <typename V> void fields(PositionTargetLocalNed& m, V&& v) {
  target_fields(m, v); v("coordinate_frame", m.coordinate_frame);
}
template <typename V> void fields(HighresImu& m, V&& v) {
  v("time_usec", m.time_usec); v("xacc", m.xacc); v("yacc", m.yacc); v("zacc", m.zacc);
  v("xgyro", m.xgyro); v("ygyro", m.ygyro); v("zgyro", m.zgyro); v("xmag", m.xmag);
  v("ymag", m.ymag); v("zmag", m.zmag); v("abs_pressure", m.abs_pressure);
  v("diff_pressure", m.diff_pressure); v("pressure_alt", m.pressure_alt);
  v("temperature", m.temperature); v("fields_updated", m.fields_updated); v("id", m.id);
}
template <typename V> void fields(DistanceSensor& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("min_distance", m.min_distance);
  v("max_distance", m.max_distance); v("current_distance", m.current_distance);
  v("type", m.type); v("id", m.id); v("orientation", m.orientation); v("covariance", m.covariance);
  v("horizontal_fov", m.horizontal_fov); v("vertical_fov", m.vertical_fov);
  v("quaternion", m.quaternion); v("signal_quality", m.signal_quality);
}
template <typename V> void fields(ExtendedSysState& m, V&& v) {
  v("vtol_state", m.vtol_state); v("landed_state", m.landed_state);
}
struct Chars {
  char* s;
  std::size_t n;  // wire length
};
template <typename V> void fields(DebugVect& m, V&& v) {
  v("time_usec", m.time_usec); v("x", m.x); v("y", m.y); v("z", m.z);
  Chars c{m.name, 10}; v("name", c);
}
template <typename V> void fields(StatusText& m, V&& v) {
  v("severity", m.severity); Chars c{m.text, 50}; v("text", c); v("id", m.id);
  v("chunk_seq", m.chunk_seq);
}
template <typename V> void fields(CameraTrackingImageStatus& m, V&& v) {
  v("point_x", m.point_x); v("point_y", m.point_y); v("radius", m.radius);
  v("rec_top_x", m.rec_top_x); v("rec_top_y", m.rec_top_y); v("rec_bottom_x", m.rec_bottom_x);
  v("rec_bottom_y", m.rec_bottom_y); v("tracking_status", m.tracking_status);
  v("tracking_mode", m.tracking_mode); v("target_data", m.target_data);
  v("camera_device_id", m.camera_device_id);
}

template <typename V> void fields(SysStatus& m, V&& v) {
  v("onboard_control_sensors_present", m.onboard_control_sensors_present);
  v("onboard_control_sensors_enabled", m.onboard_control_sensors_enabled);
  v("onboard_control_sensors_health", m.onboard_control_sensors_health); v("load", m.load);
  v("voltage_battery", m.voltage_battery); v("current_battery", m.current_battery);
  v("drop_rate_comm", m.drop_rate_comm); v("errors_comm", m.errors_comm);
  v("errors_count1", m.errors_count1); v("errors_count2", m.errors_count2);
  v("errors_count3", m.errors_count3); v("errors_count4", m.errors_count4);
  v("battery_remaining", m.battery_remaining);
  v("onboard_control_sensors_present_extended", m.present_extended);
  v("onboard_control_sensors_enabled_extended", m.enabled_extended);
  v("onboard_control_sensors_health_extended", m.health_extended);
}
template <typename V> void fields(ParamRequestRead& m, V&& v) {
  v("param_index", m.param_index); v("target_system", m.target_system);
  v("target_component", m.target_component); Chars c{m.param_id, 16}; v("param_id", c);
}
template <typename V> void fields(ParamRequestList& m, V&& v) {
  v("target_system", m.target_system); v("target_component", m.target_component);
}
template <typename V> void fields(ParamValue& m, V&& v) {
  v("param_value", m.param_value); v("param_count", m.param_count); v("param_index", m.param_index);
  Chars c{m.param_id, 16}; v("param_id", c); v("param_type", m.param_type);
}
template <typename V> void fields(ParamSet& m, V&& v) {
  v("param_value", m.param_value); v("target_system", m.target_system);
  v("target_component", m.target_component); Chars c{m.param_id, 16}; v("param_id", c);
  v("param_type", m.param_type);
}
template <typename V> void fields(GlobalPositionInt& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("lat", m.lat); v("lon", m.lon); v("alt", m.alt);
  v("relative_alt", m.relative_alt); v("vx", m.vx); v("vy", m.vy); v("vz", m.vz); v("hdg", m.hdg);
}
template <typename V> void fields(CommandInt& m, V&& v) {
  v("param1", m.param1); v("param2", m.param2); v("param3", m.param3); v("param4", m.param4);
  v("x", m.x); v("y", m.y); v("z", m.z); v("command", m.command);
  v("target_system", m.target_system); v("target_component", m.target_component);
  v("frame", m.frame); v("current", m.current); v("autocontinue", m.autocontinue);
}
template <typename V> void fields(CameraInformation& m, V&& v) {
  v("time_boot_ms", m.time_boot_ms); v("firmware_version", m.firmware_version);
  v("focal_length", m.focal_length); v("sensor_size_h", m.sensor_size_h);
  v("sensor_size_v", m.sensor_size_v); v("flags", m.flags); v("resolution_h", m.resolution_h);
  v("resolution_v", m.resolution_v); v("cam_definition_version", m.cam_definition_version);
  v("vendor_name", m.vendor_name); v("model_name", m.model_name); v("lens_id", m.lens_id);
  Chars c{m.cam_definition_uri, 140}; v("cam_definition_uri", c);
  v("gimbal_device_id", m.gimbal_device_id); v("camera_device_id", m.camera_device_id);
}

// --- JSON writer --------------------------------------------------------------------------
struct Json {
  std::string s = "{";
  bool first = true;
  void key(const char* k) {
    if (!first) s += ",";
    first = false;
    s += "\"";
    s += k;
    s += "\":";
  }
  static std::string num(float f) {
    if (std::isnan(f)) return "\"NaN\"";
    if (std::isinf(f)) return f > 0 ? "\"Infinity\"" : "\"-Infinity\"";
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", static_cast<double>(f));
    return b;
  }
  void operator()(const char* k, float& f) { key(k); s += num(f); }
  void operator()(const char* k, float (&a)[4]) {
    key(k);
    s += "[";
    for (int i = 0; i < 4; ++i) {
      if (i) s += ",";
      s += num(a[i]);
    }
    s += "]";
  }
  void operator()(const char* k, std::uint64_t& u) {
    key(k);
    s += "\"";  // string: exact in JS (BigInt on node's side)
    s += std::to_string(u);
    s += "\"";
  }
  template <typename I>
  void operator()(const char* k, I& i) { key(k); s += std::to_string(i); }
  void operator()(const char* k, std::uint8_t (&a)[32]) {
    key(k);
    s += "[";
    for (int i = 0; i < 32; ++i) {
      if (i) s += ",";
      s += std::to_string(a[i]);
    }
    s += "]";
  }
  void operator()(const char* k, Chars& c) {
    key(k);
    s += "\"";
    for (std::size_t i = 0; i < c.n && c.s[i] != '\0'; ++i) s += c.s[i];
    s += "\"";
  }
  std::string done() { return s + "}"; }
};

// --- randomizer ---------------------------------------------------------------------------
struct Random {
  std::mt19937& rng;
  int zero_pct;  // chance that a field is zero (drives truncation)
  bool zero() { return static_cast<int>(rng() % 100) < zero_pct; }
  float f() {
    if (zero()) return 0.0f;
    const unsigned r = rng() % 50;
    if (r == 0) return std::nanf("");
    std::uniform_real_distribution<float> u(-1000.f, 1000.f);
    return u(rng);
  }
  void operator()(const char*, float& x) { x = f(); }
  void operator()(const char*, float (&a)[4]) { for (float& x : a) x = f(); }
  void operator()(const char*, Chars& c) {
    const std::size_t n = zero() ? 0 : rng() % (c.n + 1);
    for (std::size_t i = 0; i < c.n; ++i) c.s[i] = i < n ? static_cast<char>('a' + rng() % 26) : '\0';
    c.s[c.n] = '\0';
  }
  void operator()(const char* k, std::uint8_t (&a)[32]) { for (auto& x : a) (*this)(k, x); }
  template <typename I>
  void operator()(const char*, I& i) {
    if (zero()) { i = 0; return; }
    std::uint64_t r = (static_cast<std::uint64_t>(rng()) << 32) | rng();
    i = static_cast<I>(r);
  }
};

std::string hex(const std::uint8_t* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}

template <typename M>
void emit_encoded(std::mt19937& rng, LinkEncoder& link, int count) {
  const MessageInfo* info = find_message(M::kId);
  for (int k = 0; k < count; ++k) {
    M m;
    Random r{rng, k == 0 ? 100 : (k == 1 ? 0 : 30)};  // all zero, none zero, mixed
    fields(m, r);
    std::uint8_t buf[kMaxFrameLen];
    const std::size_t n = link.encode(m, buf, sizeof buf);
    Json j;
    fields(m, j);
    std::printf("%s %s %s\n", info->name, hex(buf, n).c_str(), j.done().c_str());
  }
}

template <typename M>
bool print_decoded(const Frame& f) {
  if (f.msgid != M::kId) return false;
  M m = f.as<M>();
  Json j;
  fields(m, j);
  std::printf("%s %u %u %u %s\n", find_message(M::kId)->name, f.seq, f.sysid, f.compid,
              j.done().c_str());
  return true;
}

template <typename... M>
void print_any(const Frame& f) {
  (print_decoded<M>(f) || ...);
}

#define KESTREL_ALL_MESSAGES                                                               \
  Heartbeat, SetMode, AttitudeMsg, AttitudeQuaternion, LocalPositionNed, CommandLong,      \
      CommandAck, SetPositionTargetLocalNed, PositionTargetLocalNed, HighresImu,           \
      DistanceSensor, ExtendedSysState, DebugVect, StatusText, CameraTrackingImageStatus,      \
      SysStatus, ParamRequestRead, ParamRequestList, ParamValue, ParamSet, GlobalPositionInt,  \
      CommandInt, CameraInformation

template <typename... M>
void encode_all(std::mt19937& rng, LinkEncoder& link, int count) {
  (emit_encoded<M>(rng, link, count), ...);
}

}  // namespace

bool read_hex_line(const std::string& line, std::uint8_t* bytes, std::size_t cap, std::size_t& n) {
  n = 0;
  for (std::size_t i = 0; i + 1 < line.size() && n < cap; i += 2) {
    bytes[n++] = static_cast<std::uint8_t>(std::stoul(line.substr(i, 2), nullptr, 16));
  }
  return n > 0;
}

bool load_key(const char* path, SigningConfig& cfg) {
  std::string err;
  if (!load_signing_key(path, cfg.key, err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return false;
  }
  return true;
}

// Kestrel signs a few frames of every message type (what FcuProtocol does with a key).
int sign_frames(const char* key_file, long long unix_ms, int link_id) {
  SigningConfig cfg;
  if (!load_key(key_file, cfg)) return 1;
  cfg.link_id = static_cast<std::uint8_t>(link_id);
  SigningContext ctx(cfg);
  ctx.observe_time(signing_timestamp_from_unix_us(unix_ms * 1000));
  std::mt19937 rng(20261218);
  LinkEncoder link(1, kMavCompIdOnboardComputer);
  int k = 0;
  auto one = [&](auto m) {
    using M = decltype(m);
    Random r{rng, k == 0 ? 100 : 30};
    fields(m, r);
    std::uint8_t buf[kMaxFrameLen];
    std::size_t n = link.encode(m, buf, sizeof buf);
    n = ctx.sign(buf, n, sizeof buf);
    if (n == 0) return;
    std::printf("%s %s\n", find_message(M::kId)->name, hex(buf, n).c_str());
  };
  for (; k < 3; ++k) {
    one(Heartbeat{});
    one(CommandLong{});
    one(CommandAck{});
    one(SetPositionTargetLocalNed{});
    one(StatusText{});
    one(CameraTrackingImageStatus{});
  }
  return 0;
}

int verify_frames(const char* key_file) {
  SigningConfig cfg;
  if (!load_key(key_file, cfg)) return 1;
  SigningContext ctx(cfg);
  std::string line;
  while (std::getline(std::cin, line)) {
    std::uint8_t bytes[kMaxFrameLen * 2];
    std::size_t n = 0;
    read_hex_line(line, bytes, sizeof bytes, n);
    Parser p;
    int frames = 0;
    p.parse(bytes, n, [&](const Frame& f) {
      ++frames;
      const SignatureCheck c = ctx.verify(f);
      if (c == SignatureCheck::kValid) {
        std::printf("VALID %s\n", find_message(f.msgid)->name);
      } else {
        std::printf("INVALID %s\n", to_string(c));
      }
    });
    if (frames != 1) std::printf("INVALID parse\n");
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s encode|decode|sign <key> <unix ms> <link>|verify <key>\n", argv[0]);
    return 2;
  }
  if (std::strcmp(argv[1], "sign") == 0 && argc == 5) {
    return sign_frames(argv[2], std::atoll(argv[3]), std::atoi(argv[4]));
  }
  if (std::strcmp(argv[1], "verify") == 0 && argc == 3) return verify_frames(argv[2]);
  if (std::strcmp(argv[1], "encode") == 0) {
    std::mt19937 rng(20261213);
    LinkEncoder link(1, kMavCompIdOnboardComputer);
    encode_all<KESTREL_ALL_MESSAGES>(rng, link, 12);
    return 0;
  }
  if (std::strcmp(argv[1], "decode") == 0) {
    std::string line;
    while (std::getline(std::cin, line)) {
      Parser p;
      int frames = 0;
      std::uint8_t bytes[kMaxFrameLen * 2];
      std::size_t n = 0;
      read_hex_line(line, bytes, sizeof bytes, n);
      p.parse(bytes, n, [&](const Frame& f) {
        ++frames;
        print_any<KESTREL_ALL_MESSAGES>(f);
      });
      if (frames != 1) std::printf("REJECT %s\n", line.c_str());
      std::fflush(stdout);
    }
    return 0;
  }
  return 2;
}
