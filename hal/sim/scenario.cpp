#include "hal/sim/scenario.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <sys/stat.h>

#include <opencv2/core.hpp>

namespace kestrel::hal::sim {
namespace {

struct Ctx {
  std::vector<std::string>& errors;
  void err(const std::string& path, const std::string& what) { errors.push_back(path + ": " + what); }
};

bool file_exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// Checks the node is a map and has only the allowed keys.
bool check_keys(Ctx& c, const cv::FileNode& n, const std::string& path, std::initializer_list<const char*> allowed) {
  if (n.empty() || n.isNone()) return false;
  if (!n.isMap()) {
    c.err(path, "expected a mapping");
    return false;
  }
  const std::vector<std::string> keys = n.keys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string& k = keys[i];
    const std::string where = path.empty() ? k : path + "." + k;
    // cv::FileStorage keeps both entries of a repeated key and a lookup returns one: name it.
    for (std::size_t j = 0; j < i; ++j)
      if (keys[j] == k) c.err(where, "given more than once");
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      c.err(where, "unknown key (allowed: " + list + ")");
    }
  }
  return true;
}

std::string join(const std::string& path, const char* key) { return path.empty() ? key : path + "." + key; }

void get_num(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, double& v,
             double lo = -1e300, double hi = 1e300) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return;
  if (!n.isReal() && !n.isInt()) {
    c.err(join(path, key), "expected a number");
    return;
  }
  const double x = static_cast<double>(n);
  if (!std::isfinite(x) || x < lo || x > hi) {
    char b[128];
    std::snprintf(b, sizeof b, "value %g out of range [%g, %g]", x, lo, hi);
    c.err(join(path, key), b);
    return;
  }
  v = x;
}
void get_int(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, int& v, int lo, int hi) {
  double d = v;
  get_num(c, parent, path, key, d, lo, hi);
  if (d != std::floor(d)) {
    c.err(join(path, key), "expected an integer");
    return;
  }
  v = static_cast<int>(d);
}
void get_bool(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, bool& v) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return;
  if (n.isInt()) {
    const int x = static_cast<int>(n);
    if (x == 0 || x == 1) {
      v = x == 1;
      return;
    }
  } else if (n.isString()) {
    const std::string s = static_cast<std::string>(n);
    if (s == "true" || s == "false") {
      v = s == "true";
      return;
    }
  }
  c.err(join(path, key), "expected a boolean (0/1 or \"true\"/\"false\")");
}
void get_str(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, std::string& v) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return;
  if (!n.isString()) {
    c.err(join(path, key), "expected a string");
    return;
  }
  v = static_cast<std::string>(n);
}
template <typename E>
void get_enum(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, E& v,
              std::initializer_list<std::pair<const char*, E>> values) {
  std::string s;
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return;
  get_str(c, parent, path, key, s);
  if (!n.isString()) return;
  for (const auto& [name, e] : values) {
    if (s == name) {
      v = e;
      return;
    }
  }
  std::string list;
  for (const auto& [name, e] : values) list += std::string(list.empty() ? "" : "|") + name;
  c.err(join(path, key), "unknown value '" + s + "' (expected " + list + ")");
}
// A sequence of numbers of a fixed length (len > 0) or any even length (len == 0, pairs).
bool get_vec(Ctx& c, const cv::FileNode& parent, const std::string& path, const char* key, std::vector<double>& out,
             std::size_t len) {
  const cv::FileNode n = parent[key];
  if (n.empty() || n.isNone()) return false;
  if (!n.isSeq()) {
    c.err(join(path, key), "expected a sequence of numbers");
    return false;
  }
  out.clear();
  for (const auto& e : n) {
    if (!e.isReal() && !e.isInt()) {
      c.err(join(path, key), "expected a sequence of numbers");
      return false;
    }
    out.push_back(static_cast<double>(e));
  }
  if ((len > 0 && out.size() != len) || (len == 0 && out.size() % 2 != 0)) {
    c.err(join(path, key), len > 0 ? "expected " + std::to_string(len) + " numbers" : "expected (north, east) pairs");
    return false;
  }
  return true;
}
void get_bgr(Ctx& c, const cv::FileNode& parent, const std::string& path, std::array<std::uint8_t, 3>& bgr) {
  std::vector<double> v;
  if (!get_vec(c, parent, path, "bgr", v, 3)) return;
  for (std::size_t i = 0; i < 3; ++i) {
    if (v[i] < 0 || v[i] > 255) {
      c.err(join(path, "bgr"), "components must be in [0, 255]");
      return;
    }
    bgr[i] = static_cast<std::uint8_t>(v[i]);
  }
}
void get_grey(Ctx& c, const cv::FileNode& parent, const std::string& path, std::uint8_t& g) {
  double v = g;
  get_num(c, parent, path, "grey", v, 0, 255);
  g = static_cast<std::uint8_t>(v);
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void parse_structure(Ctx& c, const cv::FileNode& n, const std::string& p, StructureConfig& s) {
  if (!check_keys(c, n, p, {"kind", "north_m", "east_m", "yaw_deg", "length_m", "width_m", "height_m",
                            "canopy_radius_m", "grey", "bgr"})) {
    return;
  }
  get_enum(c, n, p, "kind", s.kind, {{"box", StructureKind::kBox}, {"pole", StructureKind::kPole}, {"tree", StructureKind::kTree}});
  if (s.kind == StructureKind::kPole) {
    s.length_m = s.width_m = 0.3;
    s.height_m = 8;
    s.grey = 90;
    s.bgr = {90, 90, 100};
  } else if (s.kind == StructureKind::kTree) {
    s.length_m = s.width_m = 0.4;
    s.height_m = 3;
    s.grey = 75;
    s.bgr = {40, 110, 45};
  }
  get_num(c, n, p, "north_m", s.north_m, -1e4, 1e4);
  get_num(c, n, p, "east_m", s.east_m, -1e4, 1e4);
  double yaw = s.yaw_rad / kDeg;
  get_num(c, n, p, "yaw_deg", yaw, -360, 360);
  s.yaw_rad = yaw * kDeg;
  get_num(c, n, p, "length_m", s.length_m, 0.05, 500);
  get_num(c, n, p, "width_m", s.width_m, 0.05, 500);
  get_num(c, n, p, "height_m", s.height_m, 0.1, 300);
  get_num(c, n, p, "canopy_radius_m", s.canopy_radius_m, 0.2, 30);
  get_grey(c, n, p, s.grey);
  get_bgr(c, n, p, s.bgr);
}

void parse_scatter(Ctx& c, const cv::FileNode& n, const std::string& p, WorldConfig& w, SimRng& rng) {
  if (!check_keys(c, n, p, {"kind", "count", "center_n_m", "center_e_m", "area_m", "keep_out_m", "height_min_m",
                            "height_max_m", "size_min_m", "size_max_m"})) {
    return;
  }
  StructureKind kind = StructureKind::kTree;
  get_enum(c, n, p, "kind", kind, {{"box", StructureKind::kBox}, {"pole", StructureKind::kPole}, {"tree", StructureKind::kTree}});
  int count = 10;
  get_int(c, n, p, "count", count, 0, static_cast<int>(kMaxStructures));
  double cn = 0, ce = 0, area = 100, keep_out = 0, hmin = 2.5, hmax = 4.0, smin = 2.0, smax = 3.5;
  if (kind == StructureKind::kBox) {
    hmin = 4;
    hmax = 12;
    smin = 4;
    smax = 10;
  } else if (kind == StructureKind::kPole) {
    hmin = 6;
    hmax = 10;
    smin = smax = 0.3;
  }
  get_num(c, n, p, "center_n_m", cn, -1e4, 1e4);
  get_num(c, n, p, "center_e_m", ce, -1e4, 1e4);
  get_num(c, n, p, "area_m", area, 1, 1e4);
  get_num(c, n, p, "keep_out_m", keep_out, 0, 1e4);
  get_num(c, n, p, "height_min_m", hmin, 0.1, 300);
  get_num(c, n, p, "height_max_m", hmax, 0.1, 300);
  get_num(c, n, p, "size_min_m", smin, 0.05, 100);
  get_num(c, n, p, "size_max_m", smax, 0.05, 100);
  for (int i = 0; i < count; ++i) {
    StructureConfig s;
    s.kind = kind;
    int tries = 0;
    do {
      s.north_m = cn + rng.uniform(-0.5, 0.5) * area;
      s.east_m = ce + rng.uniform(-0.5, 0.5) * area;
    } while (keep_out > 0 && std::hypot(s.north_m - cn, s.east_m - ce) < keep_out && ++tries < 100);
    s.height_m = rng.uniform(hmin, std::max(hmin, hmax));
    const double size = rng.uniform(smin, std::max(smin, smax));
    s.yaw_rad = rng.uniform(0, 3.14159265358979323846);
    if (kind == StructureKind::kTree) {
      s.length_m = s.width_m = 0.4;
      s.canopy_radius_m = 0.5 * size;
      s.grey = static_cast<std::uint8_t>(rng.uniform(55, 95));
      s.bgr = {static_cast<std::uint8_t>(rng.uniform(25, 50)), static_cast<std::uint8_t>(rng.uniform(90, 140)),
               static_cast<std::uint8_t>(rng.uniform(30, 60))};
    } else if (kind == StructureKind::kPole) {
      s.length_m = s.width_m = size;
      s.grey = 90;
      s.bgr = {90, 90, 100};
    } else {
      s.length_m = size;
      s.width_m = size * rng.uniform(0.6, 1.0);
      s.grey = static_cast<std::uint8_t>(rng.uniform(120, 200));
      s.bgr = {s.grey, static_cast<std::uint8_t>(s.grey * 0.95), static_cast<std::uint8_t>(s.grey * 0.9)};
    }
    if (w.structures.push_back(s) != rt::Status::kOk) {
      c.err(p, "too many structures (capacity " + std::to_string(kMaxStructures) + ")");
      return;
    }
  }
}

void parse_route(Ctx& c, const cv::FileNode& n, const std::string& p, RouteConfig& r) {
  if (!check_keys(c, n, p, {"kind", "center_n_m", "center_e_m", "size_m", "heading_deg", "speed_m_s", "accel_m_s2",
                            "fillet_m", "start_s", "pause_s", "loop", "random_points", "waypoints"})) {
    return;
  }
  get_enum(c, n, p, "kind", r.kind,
           {{"static", RouteKind::kStatic}, {"square", RouteKind::kSquare}, {"figure8", RouteKind::kFigure8},
            {"waypoints", RouteKind::kWaypoints}, {"random", RouteKind::kRandom}, {"line", RouteKind::kLine}});
  get_num(c, n, p, "center_n_m", r.center_n_m, -1e4, 1e4);
  get_num(c, n, p, "center_e_m", r.center_e_m, -1e4, 1e4);
  get_num(c, n, p, "size_m", r.size_m, 0.5, 5000);
  double hd = r.heading_rad / kDeg;
  get_num(c, n, p, "heading_deg", hd, -360, 360);
  r.heading_rad = hd * kDeg;
  get_num(c, n, p, "speed_m_s", r.speed_m_s, 0, 40);
  get_num(c, n, p, "accel_m_s2", r.accel_m_s2, 0.05, 20);
  get_num(c, n, p, "fillet_m", r.fillet_m, 0, 50);
  get_num(c, n, p, "start_s", r.start_s, 0, 1e5);
  get_num(c, n, p, "pause_s", r.pause_s, 0, 1e4);
  get_bool(c, n, p, "loop", r.loop);
  int rp = static_cast<int>(r.random_points);
  get_int(c, n, p, "random_points", rp, 2, static_cast<int>(kMaxWaypoints));
  r.random_points = static_cast<std::uint32_t>(rp);
  std::vector<double> wp;
  if (get_vec(c, n, p, "waypoints", wp, 0)) {
    r.waypoints.clear();
    for (std::size_t i = 0; i + 1 < wp.size(); i += 2) {
      if (r.waypoints.push_back(Eigen::Vector2d(wp[i], wp[i + 1])) != rt::Status::kOk) {
        c.err(join(p, "waypoints"), "too many waypoints (capacity " + std::to_string(kMaxWaypoints) + ")");
        break;
      }
    }
  }
  if (r.kind == RouteKind::kWaypoints && r.waypoints.size() < 2) c.err(join(p, "waypoints"), "kind waypoints needs at least 2 points");
}

void parse_target(Ctx& c, const cv::FileNode& n, const std::string& p, TargetConfig& t) {
  if (!check_keys(c, n, p, {"name", "kind", "followed", "length_m", "width_m", "height_m", "grey", "bgr", "route"})) return;
  std::string name = "target";
  get_str(c, n, p, "name", name);
  std::snprintf(t.name.data(), t.name.size(), "%s", name.c_str());
  get_enum(c, n, p, "kind", t.kind, {{"vehicle", TargetKind::kVehicle}, {"person", TargetKind::kPerson}});
  if (t.kind == TargetKind::kPerson) {
    t.length_m = 0.5;
    t.width_m = 0.6;
    t.height_m = 1.8;
    t.grey = 170;
    t.bgr = {40, 160, 230};
  }
  get_bool(c, n, p, "followed", t.followed);
  get_num(c, n, p, "length_m", t.length_m, 0.1, 30);
  get_num(c, n, p, "width_m", t.width_m, 0.1, 30);
  get_num(c, n, p, "height_m", t.height_m, 0.1, 10);
  get_grey(c, n, p, t.grey);
  get_bgr(c, n, p, t.bgr);
  if (n["route"].empty()) {
    c.err(join(p, "route"), "missing (every target needs a route; kind: static for a parked one)");
  } else {
    parse_route(c, n["route"], join(p, "route"), t.route);
  }
}

void parse_fault(Ctx& c, const cv::FileNode& n, const std::string& p, FaultWindow& f) {
  if (!check_keys(c, n, p, {"kind", "start_s", "duration_s", "value", "target"})) return;
  if (n["kind"].empty()) c.err(join(p, "kind"), "missing");
  get_enum(c, n, p, "kind", f.kind,
           {{"camera_drop", FaultKind::kCameraDrop}, {"camera_stall", FaultKind::kCameraStall},
            {"attitude_stale", FaultKind::kAttitudeStale}, {"imu_stale", FaultKind::kImuStale},
            {"range_outliers", FaultKind::kRangeOutliers}, {"range_dropout", FaultKind::kRangeDropout},
            {"uart_loss", FaultKind::kUartLoss}, {"uart_corrupt", FaultKind::kUartCorrupt},
            {"heartbeat_loss", FaultKind::kHeartbeatLoss}, {"telemetry_loss", FaultKind::kTelemetryLoss},
            {"target_occlusion", FaultKind::kTargetOcclusion}, {"exposure", FaultKind::kExposure}});
  get_num(c, n, p, "start_s", f.start_s, 0, 1e6);
  get_num(c, n, p, "duration_s", f.duration_s, 0, 1e6);
  const bool prob = f.kind == FaultKind::kCameraDrop || f.kind == FaultKind::kRangeOutliers ||
                    f.kind == FaultKind::kRangeDropout || f.kind == FaultKind::kUartLoss || f.kind == FaultKind::kUartCorrupt;
  get_num(c, n, p, "value", f.value, 0, prob ? 1.0 : 10.0);
  get_int(c, n, p, "target", f.target, -1, static_cast<int>(kMaxTargets) - 1);
}

void parse_designation(Ctx& c, const cv::FileNode& n, const std::string& p, Designation& d) {
  if (!check_keys(c, n, p, {"t", "target", "as"})) return;
  if (n["t"].empty()) c.err(join(p, "t"), "missing");
  get_num(c, n, p, "t", d.t_s, 0, 1e6);
  get_int(c, n, p, "target", d.target, -1, static_cast<int>(kMaxTargets) - 1);
  get_enum(c, n, p, "as", d.as, {{"rectangle", DesignateAs::kRectangle}, {"point", DesignateAs::kPoint}});
}

void parse(Ctx& c, const cv::FileNode& root, Scenario& s) {
  check_keys(c, root, "", {"name", "description", "duration_s", "seed", "settle_s", "turn_exclusion_s", "physics_dt_s",
                           "app_config", "height_sp_m", "world", "targets", "vehicle", "camera", "fcu", "uart", "faults",
                           "designate", "pass"});
  get_str(c, root, "", "name", s.name);
  get_str(c, root, "", "description", s.description);
  get_num(c, root, "", "duration_s", s.duration_s, 0.1, 36000);
  double seed = static_cast<double>(s.sim.seed);
  get_num(c, root, "", "seed", seed, 0, 4294967295.0);
  s.sim.seed = static_cast<std::uint64_t>(seed);
  get_num(c, root, "", "settle_s", s.settle_s, 0, 36000);
  get_num(c, root, "", "turn_exclusion_s", s.turn_exclusion_s, 0, 60);
  get_num(c, root, "", "physics_dt_s", s.sim.physics_dt_s, 1e-4, 0.01);
  get_str(c, root, "", "app_config", s.app_config);
  get_num(c, root, "", "height_sp_m", s.height_sp_m, 1, 200);

  WorldConfig& w = s.sim.world;
  w.seed = s.sim.seed;
  const cv::FileNode wn = root["world"];
  if (check_keys(c, wn, "world", {"ground_size_m", "texel_m", "texture_contrast", "sky_grey", "structures", "scatter"})) {
    get_num(c, wn, "world", "ground_size_m", w.ground_size_m, 20, 480);
    get_num(c, wn, "world", "texel_m", w.texel_m, 0.02, 1.0);
    get_num(c, wn, "world", "texture_contrast", w.texture_contrast, 0, 3);
    double sky = w.sky_grey;
    get_num(c, wn, "world", "sky_grey", sky, 0, 255);
    w.sky_grey = static_cast<std::uint8_t>(sky);
    if (w.ground_size_m / w.texel_m > 8192) c.err("world.texel_m", "ground_size_m / texel_m must be <= 8192");
    const cv::FileNode sn = wn["structures"];
    if (!sn.empty() && !sn.isNone()) {
      if (!sn.isSeq()) c.err("world.structures", "expected a sequence");
      int i = 0;
      for (const auto& e : sn) {
        StructureConfig st;
        const std::string p = "world.structures[" + std::to_string(i++) + "]";
        parse_structure(c, e, p, st);
        if (w.structures.push_back(st) != rt::Status::kOk) c.err(p, "too many structures");
      }
    }
    const cv::FileNode sc = wn["scatter"];
    if (!sc.empty() && !sc.isNone()) {
      if (!sc.isSeq()) c.err("world.scatter", "expected a sequence");
      SimRng rng(s.sim.seed, 701);
      int i = 0;
      for (const auto& e : sc) parse_scatter(c, e, "world.scatter[" + std::to_string(i++) + "]", w, rng);
    }
  }
  const cv::FileNode tn = root["targets"];
  if (!tn.empty() && !tn.isNone()) {
    if (!tn.isSeq()) c.err("targets", "expected a sequence");
    int i = 0;
    for (const auto& e : tn) {
      TargetConfig t;
      const std::string p = "targets[" + std::to_string(i++) + "]";
      parse_target(c, e, p, t);
      if (w.targets.push_back(t) != rt::Status::kOk) c.err(p, "too many targets (capacity " + std::to_string(kMaxTargets) + ")");
    }
  }
  int followed = 0;
  for (const auto& t : w.targets) followed += t.followed ? 1 : 0;
  if (followed > 1) c.err("targets", "more than one target has followed: 1");

  const cv::FileNode vn = root["vehicle"];
  VehicleParams& vp = s.sim.vehicle;
  if (check_keys(c, vn, "vehicle", {"start_n_m", "start_e_m", "height_m", "start_yaw_deg", "mass_kg", "thrust_max_g",
                                     "max_tilt_deg", "tau_thrust_s", "tau_rate_s", "att_gain", "drag_lin", "drag_quad",
                                     "wind_n_m_s", "wind_e_m_s", "gust_sigma_m_s", "gust_tau_s"})) {
    double n0 = s.sim.start_pos_ned.x(), e0 = s.sim.start_pos_ned.y(), h0 = -s.sim.start_pos_ned.z(), yaw = s.sim.start_yaw_rad / kDeg;
    get_num(c, vn, "vehicle", "start_n_m", n0, -1e4, 1e4);
    get_num(c, vn, "vehicle", "start_e_m", e0, -1e4, 1e4);
    get_num(c, vn, "vehicle", "height_m", h0, 0.5, 300);
    get_num(c, vn, "vehicle", "start_yaw_deg", yaw, -360, 360);
    s.sim.start_pos_ned = Eigen::Vector3d(n0, e0, -h0);
    s.sim.start_yaw_rad = yaw * kDeg;
    get_num(c, vn, "vehicle", "mass_kg", vp.mass_kg, 0.1, 100);
    get_num(c, vn, "vehicle", "thrust_max_g", vp.thrust_max_g, 1.1, 10);
    double tilt = vp.max_tilt_rad / kDeg;
    get_num(c, vn, "vehicle", "max_tilt_deg", tilt, 5, 80);
    vp.max_tilt_rad = tilt * kDeg;
    get_num(c, vn, "vehicle", "tau_thrust_s", vp.tau_thrust_s, 0.001, 2);
    get_num(c, vn, "vehicle", "tau_rate_s", vp.tau_rate_s, 0.001, 2);
    get_num(c, vn, "vehicle", "att_gain", vp.att_gain, 0.5, 50);
    get_num(c, vn, "vehicle", "drag_lin", vp.drag_lin, 0, 10);
    get_num(c, vn, "vehicle", "drag_quad", vp.drag_quad, 0, 10);
    get_num(c, vn, "vehicle", "wind_n_m_s", vp.wind_mean.x(), -30, 30);
    get_num(c, vn, "vehicle", "wind_e_m_s", vp.wind_mean.y(), -30, 30);
    get_num(c, vn, "vehicle", "gust_sigma_m_s", vp.gust_sigma_m_s, 0, 20);
    get_num(c, vn, "vehicle", "gust_tau_s", vp.gust_tau_s, 0.05, 60);
  }
  const cv::FileNode cn = root["camera"];
  SimCameraConfig& cc = s.sim.camera;
  if (check_keys(c, cn, "camera", {"width", "height", "hfov_deg", "fps", "dist", "pitch_down_deg", "latency_ms",
                                    "jitter_ms", "noise_sigma", "exposure_amp", "exposure_period_s", "motion_blur", "antialias"})) {
    int wdt = cc.intrinsics.width, hgt = cc.intrinsics.height;
    double hfov = 70;
    get_int(c, cn, "camera", "width", wdt, 32, 4096);
    get_int(c, cn, "camera", "height", hgt, 32, 4096);
    get_num(c, cn, "camera", "hfov_deg", hfov, 10, 150);
    const auto dist = cc.intrinsics.dist;
    cc.intrinsics = algo::intrinsics_from_hfov(wdt, hgt, hfov);
    cc.intrinsics.dist = dist;
    std::vector<double> d;
    if (get_vec(c, cn, "camera", "dist", d, 5)) {
      for (std::size_t i = 0; i < 5; ++i) cc.intrinsics.dist[i] = d[i];
    }
    get_num(c, cn, "camera", "fps", cc.fps, 1, 240);
    double pitch = cc.mount.pitch_down_rad / kDeg;
    get_num(c, cn, "camera", "pitch_down_deg", pitch, 0, 90);
    cc.mount.pitch_down_rad = pitch * kDeg;
    double lat = cc.latency_s * 1e3, jit = cc.jitter_s * 1e3;
    get_num(c, cn, "camera", "latency_ms", lat, 0, 1000);
    get_num(c, cn, "camera", "jitter_ms", jit, 0, 100);
    cc.latency_s = lat * 1e-3;
    cc.jitter_s = jit * 1e-3;
    get_num(c, cn, "camera", "noise_sigma", cc.noise_sigma, 0, 50);
    get_num(c, cn, "camera", "exposure_amp", cc.exposure_amp, 0, 0.9);
    get_num(c, cn, "camera", "exposure_period_s", cc.exposure_period_s, 0.1, 1e4);
    get_bool(c, cn, "camera", "motion_blur", cc.motion_blur);
    get_bool(c, cn, "camera", "antialias", cc.antialias);
  }
  const cv::FileNode fn = root["fcu"];
  SimFcuConfig& fc = s.sim.fcu;
  if (check_keys(c, fn, "fcu", {"setpoint_timeout_s", "auto_offboard", "vel_gain", "pos_gain", "accel_limit_m_s2",
                                 "attitude_hz", "imu_hz", "local_position_hz", "distance_hz", "attitude_sigma_deg",
                                 "attitude_bias_deg", "gyro_sigma_rad_s", "gyro_bias_rad_s", "accel_sigma_m_s2",
                                 "accel_bias_m_s2", "range_sigma_m", "range_min_m", "range_max_m", "range_dropout_prob",
                                 "range_outlier_prob", "start_follow_s", "restart_follow_s"})) {
    get_num(c, fn, "fcu", "start_follow_s", fc.start_follow_s, -1, 1e5);
    get_num(c, fn, "fcu", "restart_follow_s", fc.restart_follow_s, -1, 1e5);
    get_num(c, fn, "fcu", "setpoint_timeout_s", fc.setpoint_timeout_s, 0.05, 60);
    get_bool(c, fn, "fcu", "auto_offboard", fc.auto_offboard);
    get_num(c, fn, "fcu", "vel_gain", fc.vel_gain, 0.1, 20);
    get_num(c, fn, "fcu", "pos_gain", fc.pos_gain, 0.05, 20);
    get_num(c, fn, "fcu", "accel_limit_m_s2", fc.accel_limit_m_s2, 0.5, 30);
    get_num(c, fn, "fcu", "attitude_hz", fc.attitude_hz, 0, 500);
    get_num(c, fn, "fcu", "imu_hz", fc.imu_hz, 0, 500);
    get_num(c, fn, "fcu", "local_position_hz", fc.local_position_hz, 0, 500);
    get_num(c, fn, "fcu", "distance_hz", fc.distance_hz, 0, 500);
    double as = fc.imu.attitude_sigma_rad / kDeg, ab = fc.imu.attitude_bias_rad / kDeg;
    get_num(c, fn, "fcu", "attitude_sigma_deg", as, 0, 20);
    get_num(c, fn, "fcu", "attitude_bias_deg", ab, -20, 20);
    fc.imu.attitude_sigma_rad = as * kDeg;
    fc.imu.attitude_bias_rad = ab * kDeg;
    get_num(c, fn, "fcu", "gyro_sigma_rad_s", fc.imu.gyro_sigma_rad_s, 0, 5);
    get_num(c, fn, "fcu", "gyro_bias_rad_s", fc.imu.gyro_bias_rad_s, 0, 5);
    get_num(c, fn, "fcu", "accel_sigma_m_s2", fc.imu.accel_sigma_m_s2, 0, 20);
    get_num(c, fn, "fcu", "accel_bias_m_s2", fc.imu.accel_bias_m_s2, 0, 20);
    get_num(c, fn, "fcu", "range_sigma_m", fc.range.sigma_m, 0, 10);
    get_num(c, fn, "fcu", "range_min_m", fc.range.min_m, 0, 100);
    get_num(c, fn, "fcu", "range_max_m", fc.range.max_m, 0.5, 600);
    get_num(c, fn, "fcu", "range_dropout_prob", fc.range.dropout_prob, 0, 1);
    get_num(c, fn, "fcu", "range_outlier_prob", fc.range.outlier_prob, 0, 1);
  }
  const cv::FileNode un = root["uart"];
  if (check_keys(c, un, "uart", {"latency_ms", "baud", "loss_prob", "corrupt_prob"})) {
    double lat = s.sim.uart_latency_s * 1e3, baud = s.sim.uart_baud;
    get_num(c, un, "uart", "latency_ms", lat, 0, 1000);
    get_num(c, un, "uart", "baud", baud, 0, 1e8);
    s.sim.uart_latency_s = lat * 1e-3;
    s.sim.uart_baud = static_cast<std::uint32_t>(baud);
    get_num(c, un, "uart", "loss_prob", s.sim.uart_faults.loss_prob, 0, 1);
    get_num(c, un, "uart", "corrupt_prob", s.sim.uart_faults.corrupt_prob, 0, 1);
  }
  const cv::FileNode fa = root["faults"];
  if (!fa.empty() && !fa.isNone()) {
    if (!fa.isSeq()) c.err("faults", "expected a sequence");
    int i = 0;
    for (const auto& e : fa) {
      FaultWindow f;
      const std::string p = "faults[" + std::to_string(i++) + "]";
      parse_fault(c, e, p, f);
      if (s.sim.faults.push_back(f) != rt::Status::kOk) c.err(p, "too many faults (capacity " + std::to_string(kMaxFaults) + ")");
    }
  }
  const cv::FileNode dn = root["designate"];
  if (!dn.empty() && !dn.isNone()) {
    if (!dn.isSeq()) c.err("designate", "expected a sequence");
    int i = 0;
    int followed = -1;
    for (std::size_t k = 0; k < s.sim.world.targets.size(); ++k)
      if (s.sim.world.targets[k].followed && followed < 0) followed = static_cast<int>(k);
    for (const auto& e : dn) {
      Designation d;
      const std::string p = "designate[" + std::to_string(i++) + "]";
      parse_designation(c, e, p, d);
      // The report scores the followed target: the operator designates that one.
      if (followed < 0) c.err(p, "no target has followed: 1 (the designated target is the one scored)");
      else if (d.target >= 0 && d.target != followed)
        c.err(join(p, "target"), std::to_string(d.target) + " is not the followed target (targets[" + std::to_string(followed) +
                                     "], the one scored)");
      if (!s.sim.designations.empty() && d.t_s < s.sim.designations[s.sim.designations.size() - 1].t_s)
        c.err(join(p, "t"), "designations must be in time order");
      if (s.sim.designations.push_back(d) != rt::Status::kOk)
        c.err(p, "too many designations (capacity " + std::to_string(kMaxDesignations) + ")");
    }
  }
  const cv::FileNode pn = root["pass"];
  PassCriteria& pc = s.pass;
  if (check_keys(c, pn, "pass", {"max_lost_s", "follow_rms_max", "follow_max_max", "yaw_rms_max", "mota_min",
                                  "max_id_switches", "max_switches_to_other", "max_overruns", "max_heap_after_init",
                                  "min_speedup"})) {
    get_num(c, pn, "pass", "max_lost_s", pc.max_lost_s, 0, 1e6);
    get_num(c, pn, "pass", "follow_rms_max", pc.follow_rms_max, 0, 100);
    get_num(c, pn, "pass", "follow_max_max", pc.follow_max_max, 0, 100);
    get_num(c, pn, "pass", "yaw_rms_max", pc.yaw_rms_max, 0, 10);
    get_num(c, pn, "pass", "mota_min", pc.mota_min, -1e6, 1);
    get_num(c, pn, "pass", "max_id_switches", pc.max_id_switches, 0, 1e6);
    get_num(c, pn, "pass", "max_switches_to_other", pc.max_switches_to_other, 0, 1e6);
    get_num(c, pn, "pass", "max_overruns", pc.max_overruns, 0, 1e9);
    get_num(c, pn, "pass", "max_heap_after_init", pc.max_heap_after_init, 0, 1e9);
    get_num(c, pn, "pass", "min_speedup", pc.min_speedup, 0, 1e6);
  }
}

// The textured ground is finite (world.ground_size_m, centred on the origin). Beyond it the
// camera sees the sky grey: no corners, so a target there (or the ground ahead of it that the
// camera looks at) is no longer a tracking problem but a world artefact. Found when the
// followed car of the 150 m line scenarios drove off the 200 m ground at ~41 s: every loss
// after that was the world's edge. Each target must stay kGroundMarginM inside the edge for the
// whole run (the camera, 45 deg down at 15 m, sees about 25 m beyond the point it looks at), and
// the vehicle must start over the ground.
constexpr double kGroundMarginM = 30.0;

void check_ground_coverage(World& probe, const Scenario& sc, const std::string& path, std::vector<std::string>& errors) {
  const double half = 0.5 * sc.sim.world.ground_size_m;
  const std::size_t n = probe.target_count();
  std::array<double, kMaxTargets> worst{};
  constexpr double kDt = 0.1;
  const int steps = static_cast<int>(std::ceil(sc.duration_s / kDt));
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) probe.step(k * kDt, kDt);
    for (std::size_t i = 0; i < n; ++i) worst[i] = std::max(worst[i], probe.target(i).pos_ne.cwiseAbs().maxCoeff());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (worst[i] <= half - kGroundMarginM) continue;
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  ": targets[%zu] ('%s'): reaches %.1f m from the origin (N or E) within duration_s; the textured "
                  "ground ends at %.1f m and a target must stay %.0f m inside it: enlarge world.ground_size_m or "
                  "move the route",
                  i, sc.sim.world.targets[i].name.data(), worst[i], half, kGroundMarginM);
    errors.push_back(path + buf);
  }
  const Eigen::Vector3d& v = sc.sim.start_pos_ned;
  if (std::max(std::abs(v.x()), std::abs(v.y())) > half)
    errors.push_back(path + ": vehicle: starts outside the textured ground (world.ground_size_m)");
}

}  // namespace

bool load_scenario(const std::string& name_or_file, const std::string& scenario_dir, Scenario& out,
                   std::vector<std::string>& errors) {
  errors.clear();
  std::string path = name_or_file;
  if (!file_exists(path)) {
    const std::string bundled = scenario_dir + "/" + name_or_file + ".yaml";
    if (file_exists(bundled)) {
      path = bundled;
    } else {
      errors.push_back("scenario '" + name_or_file + "': no such file, and no bundled " + bundled);
      return false;
    }
  }
  // Init-time code: the large temporaries (a fresh Scenario, the probe World and its config,
  // ~140 KB together) live on the heap, not on the stack (memory audit: no frame > 64 KiB).
  {
    const auto fresh = std::make_unique<Scenario>();
    out = *fresh;
  }
  out.source_path = path;
  Ctx c{errors};
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) {
      errors.push_back(path + ": cannot open (not YAML/XML/JSON?)");
      return false;
    }
    parse(c, fs.root(), out);
  } catch (const cv::Exception& e) {
    errors.push_back(path + ": parse error: " + e.what());
    return false;
  }
  if (out.name.empty()) {
    const auto slash = path.find_last_of('/');
    std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    const auto dot = base.rfind('.');
    out.name = dot == std::string::npos ? base : base.substr(0, dot);
  }
  // Resolve app_config relative to the scenario file.
  if (!out.app_config.empty() && out.app_config[0] != '/') {
    const auto slash = path.find_last_of('/');
    if (slash != std::string::npos) out.app_config = path.substr(0, slash + 1) + out.app_config;
  }
  if (errors.empty()) {
    // Build-level check of the world (routes, sizes) so a bad route is reported at load time.
    const auto probe = std::make_unique<World>();
    const auto wc = std::make_unique<WorldConfig>(out.sim.world);
    wc->ground_size_m = 40;  // cheap texture; only the routes are checked here
    wc->texel_m = 0.5;
    const WorldStatus st = probe->build(*wc);
    if (st != WorldStatus::kOk) {
      errors.push_back(path + ": targets: a route is degenerate (repeated waypoint, < 2 points) or too long");
    } else {
      check_ground_coverage(*probe, out, path, errors);
    }
  }
  return errors.empty();
}

}  // namespace kestrel::hal::sim
