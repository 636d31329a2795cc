// Simulated world for kestrel-sim (hal/sim): a flat textured ground plane (NED, ground at D = 0),
// static 3D structure (boxes, poles, trees: parallax and occlusion) and ground targets (textured
// boxes, vehicle or person sized) driven along routes: a square with 90 deg corners (the
// paper's "Results" experiment), a figure-eight, stop-and-go, random waypoints, straight lines
// and parked targets, each with a speed, an acceleration limit, a start time and optional
// pauses. Ground texture: seeded multi-octave value noise plus random patches, grey, with no
// detail finer than ~2 texels so the renderer's bilinear sampling does not alias. Also ray
// casts for the rangefinder and for target visibility (occlusion ground truth).
// Capacity limits: kMaxStructures structures, kMaxTargets targets, kMaxWaypoints waypoints per
// route (routes are compiled into at most kMaxSegments line/arc segments). Allocates only in
// build() (the texture); step() and the queries are allocation-free.
#pragma once
#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hal/sim/sim_rng.h"
#include "rtos_shim/containers/static_vector.h"

namespace kestrel::hal::sim {

constexpr std::size_t kMaxStructures = 96;
constexpr std::size_t kMaxTargets = 8;
constexpr std::size_t kMaxWaypoints = 64;
constexpr std::size_t kMaxSegments = 2 * kMaxWaypoints + 2;
constexpr std::size_t kMaxNameLen = 24;

enum class StructureKind : std::uint8_t { kBox, kPole, kTree };

struct StructureConfig {
  StructureKind kind = StructureKind::kBox;
  double north_m = 0, east_m = 0;  // footprint centre on the ground
  double yaw_rad = 0;
  double length_m = 4, width_m = 4, height_m = 6;  // box/pole size; tree: trunk size (<= 0.6 m) and height
  double canopy_radius_m = 2.5;                     // trees only: canopy sphere radius
  std::uint8_t grey = 140;                          // albedo (0..255)
  std::array<std::uint8_t, 3> bgr{140, 140, 140};   // colour for the annotated video
};

enum class RouteKind : std::uint8_t { kStatic, kSquare, kFigure8, kWaypoints, kRandom, kLine };

struct RouteConfig {
  RouteKind kind = RouteKind::kStatic;
  double center_n_m = 0, center_e_m = 0;  // square/figure8/random: centre; static/line: start
  double size_m = 40;        // square side, figure-eight width, random area side, line length
  double heading_rad = 0;    // line direction; square: orientation of the first side
  double speed_m_s = 3;
  double accel_m_s2 = 2;     // speed changes (start, stop, pauses) are limited by this
  double fillet_m = 1.0;     // corner radius (0: sharp corners; the target stops to turn)
  double start_s = 0;        // starts moving at this time
  double pause_s = 0;        // stop-and-go: pause this long at every waypoint
  bool loop = true;          // closed routes repeat; open routes stop at the end
  std::uint32_t random_points = 8;
  rt::StaticVector<Eigen::Vector2d, kMaxWaypoints> waypoints;  // kWaypoints: (north, east)
};

enum class TargetKind : std::uint8_t { kVehicle, kPerson };

struct TargetConfig {
  std::array<char, kMaxNameLen> name{};
  TargetKind kind = TargetKind::kVehicle;
  double length_m = 4.5, width_m = 1.9, height_m = 1.5;
  std::uint8_t grey = 215;
  std::array<std::uint8_t, 3> bgr{60, 60, 230};
  bool followed = false;  // the one the vehicle is meant to follow (ground truth for metrics)
  RouteConfig route;
};

struct WorldConfig {
  std::uint64_t seed = 1;
  double ground_size_m = 200;      // square ground texture, centred on the origin
  double texel_m = 0.06;           // ground texture resolution
  double texture_contrast = 1.0;   // scales the noise amplitude (low-texture scenarios)
  std::uint8_t sky_grey = 205;
  rt::StaticVector<StructureConfig, kMaxStructures> structures;
  rt::StaticVector<TargetConfig, kMaxTargets> targets;
};

// A compiled route: line and arc segments parameterised by arc length.
struct RouteSegment {
  bool arc = false;
  Eigen::Vector2d a = Eigen::Vector2d::Zero();  // line: start; arc: centre
  Eigen::Vector2d b = Eigen::Vector2d::Zero();  // line: end
  double radius = 0, angle0 = 0, sweep = 0;     // arc (signed sweep)
  double s0 = 0, length = 0;                    // start arc length, length
};

struct TargetState {
  Eigen::Vector2d pos_ne = Eigen::Vector2d::Zero();  // north, east of the footprint centre
  Eigen::Vector2d vel_ne = Eigen::Vector2d::Zero();
  Eigen::Vector2d acc_ne = Eigen::Vector2d::Zero();
  double heading_rad = 0;
  double speed_m_s = 0;
  double s_m = 0;            // arc length travelled along the route
  double pause_left_s = 0;
  std::uint32_t next_stop = 0;  // stops passed so far (all laps)
  bool moving = false;
};

// Oriented box on the ground (structures and targets): its 8 corners, NED.
struct GroundBox {
  Eigen::Vector2d center_ne = Eigen::Vector2d::Zero();
  double yaw_rad = 0, length_m = 1, width_m = 1, height_m = 1, base_d_m = 0;  // base_d: D of the bottom (0 = on the ground)
  void corners(std::array<Eigen::Vector3d, 8>& c) const;  // 0..3 bottom, 4..7 top (same order)
  // Ray p + t d, t in [0, t_max]: smallest hit t or a negative value.
  double ray_hit(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t_max) const;
};

enum class WorldStatus : std::uint8_t { kOk, kBadConfig, kTooManySegments };

class World {
 public:
  World() = default;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Builds the texture and compiles the routes (allocates). Targets start at their route start.
  WorldStatus build(const WorldConfig& cfg);
  const WorldConfig& config() const { return cfg_; }

  // Advances the targets by dt_s (allocation-free). t_s: world time after the step.
  void step(double t_s, double dt_s);

  const cv::Mat& ground_texture() const { return texture_; }  // CV_8UC1
  double texel_m() const { return cfg_.texel_m; }
  double ground_origin_m() const { return -0.5 * cfg_.ground_size_m; }  // N and E of texel (0,0)

  std::size_t target_count() const { return cfg_.targets.size(); }
  const TargetState& target(std::size_t i) const { return targets_[i]; }
  GroundBox target_box(std::size_t i) const;
  int followed_index() const { return followed_; }  // -1 when no target is marked followed
  GroundBox structure_box(std::size_t i) const;     // boxes, poles and tree trunks
  // Tree canopy sphere (centre NED, radius); false if structure i is not a tree.
  bool canopy(std::size_t i, Eigen::Vector3d& c, double& r) const;

  // First hit of the ray p + t d (|d| = 1) with ground, structure or (optionally) targets;
  // returns t or a negative value beyond t_max.
  double raycast(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t_max, bool targets) const;
  // Fraction (0..1) of a target's 5 sample points (centre and 4 top corners) visible from `eye`
  // (not behind a structure).
  double visible_fraction(std::size_t target, const Eigen::Vector3d& eye) const;

  const rt::StaticVector<RouteSegment, kMaxSegments>& route(std::size_t i) const { return routes_[i]; }
  // Position and unit tangent at arc length s along route i (wraps for looping routes).
  void route_point(std::size_t i, double s, Eigen::Vector2d& p, Eigen::Vector2d& tangent) const;

 private:
  WorldStatus compile_route(std::size_t i, SimRng& rng);
  double route_length(std::size_t i) const;

  WorldConfig cfg_;
  cv::Mat texture_;
  std::array<rt::StaticVector<RouteSegment, kMaxSegments>, kMaxTargets> routes_{};
  std::array<rt::StaticVector<double, kMaxWaypoints + 1>, kMaxTargets> stops_{};  // s of pause points
  std::array<TargetState, kMaxTargets> targets_{};
  std::array<bool, kMaxTargets> closed_{};
  int followed_ = -1;
};

}  // namespace kestrel::hal::sim
