// hal/sim world and renderer: route geometry and timing, occlusion ground truth, determinism,
// renderer geometry (ground texture and boxes land where the camera model projects them),
// allocation-free rendering.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "hal/sim/renderer.h"
#include "hal/sim/scenario.h"
#include "hal/sim/world.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal::sim;

namespace {
constexpr double kPi = 3.14159265358979323846;

WorldConfig small_world(std::uint64_t seed) {
  WorldConfig wc;
  wc.seed = seed;
  wc.ground_size_m = 90;
  wc.texel_m = 0.06;
  return wc;
}

double route_len(const World& w, std::size_t i) {
  const auto& r = w.route(i);
  return r.back().s0 + r.back().length;
}

kestrel::algo::CameraModel make_camera(bool distorted) {
  auto k = kestrel::algo::intrinsics_from_hfov(640, 480, 70);
  if (distorted) k.dist = {-0.08, 0.012, 0.0005, -0.0003, 0};
  kestrel::algo::CameraModel cam;
  REQUIRE(cam.init(k) == kestrel::algo::CameraStatus::kOk);
  return cam;
}

double bilinear(const cv::Mat& tex, double u, double v) {
  const int x = static_cast<int>(std::floor(u)), y = static_cast<int>(std::floor(v));
  const double fx = u - x, fy = v - y;
  auto at = [&](int yy, int xx) { return static_cast<double>(tex.at<std::uint8_t>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * at(y, x) + fx * at(y, x + 1)) + fy * ((1 - fx) * at(y + 1, x) + fx * at(y + 1, x + 1));
}
}  // namespace

TEST_CASE("square route: length, corners, speed limit and a full lap of heading", "[sim][world]") {
  WorldConfig wc = small_world(1);
  TargetConfig tc;
  tc.followed = true;
  tc.route.kind = RouteKind::kSquare;
  tc.route.size_m = 40;
  tc.route.speed_m_s = 3;
  tc.route.fillet_m = 2;
  tc.route.start_s = 1.0;
  (void)wc.targets.push_back(tc);
  tc.followed = false;
  tc.route.fillet_m = 0;
  (void)wc.targets.push_back(tc);
  World w;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  REQUIRE(w.followed_index() == 0);
  // Filleted corners shorten each corner by 2 t - r phi with t = r (90 deg).
  CHECK(route_len(w, 0) == Approx(160 - 4 * (2 * 2 - 2 * kPi / 2)).epsilon(1e-9));
  CHECK(route_len(w, 1) == Approx(160).epsilon(1e-12));
  const Eigen::Vector2d start = w.target(1).pos_ne;
  CHECK(start.x() == Approx(-20));
  CHECK(start.y() == Approx(-20));
  double max_speed = 0, heading_travel = 0, prev_heading = w.target(0).heading_rad;
  bool moved_before_start = false, hit_corner = false;
  const double dt = 0.005;
  double t = 0;
  for (int i = 0; i < 200 * 70; ++i) {
    t += dt;
    w.step(t, dt);
    if (t < 1.0 && w.target(0).moving) moved_before_start = true;
    max_speed = std::max(max_speed, w.target(0).speed_m_s);
    double dh = w.target(0).heading_rad - prev_heading;
    while (dh > kPi) dh -= 2 * kPi;
    while (dh < -kPi) dh += 2 * kPi;
    heading_travel += dh;
    prev_heading = w.target(0).heading_rad;
    const Eigen::Vector2d p = w.target(1).pos_ne;
    if ((p - Eigen::Vector2d(20, -20)).norm() < 1e-6 && w.target(1).speed_m_s == 0) hit_corner = true;
  }
  CHECK_FALSE(moved_before_start);
  CHECK(max_speed <= 3.0 + 1e-9);
  CHECK(max_speed > 2.99);
  CHECK(std::abs(heading_travel) > 2 * kPi - 0.1);  // more than one lap of turning in 70 s
  CHECK(hit_corner);                                // sharp corners: the target stops to turn
  // The sharp-cornered target is slower (it stops at each corner): it has covered less path.
  CHECK(w.target(1).s_m < w.target(0).s_m);
}

TEST_CASE("stop-and-go pauses at every waypoint for pause_s", "[sim][world]") {
  WorldConfig wc = small_world(2);
  TargetConfig tc;
  tc.route.kind = RouteKind::kWaypoints;
  (void)tc.route.waypoints.push_back({0, 0});
  (void)tc.route.waypoints.push_back({10, 0});
  (void)tc.route.waypoints.push_back({10, 10});
  tc.route.loop = false;
  tc.route.pause_s = 2.0;
  tc.route.speed_m_s = 2;
  tc.route.accel_m_s2 = 1.5;
  (void)wc.targets.push_back(tc);
  World w;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  const double dt = 0.01;
  double stopped_mid = 0;
  for (int i = 1; i <= 3000; ++i) {
    w.step(i * dt, dt);
    const auto& s = w.target(0);
    if (!s.moving && (s.pos_ne - Eigen::Vector2d(9, 0)).norm() < 0.05) stopped_mid += dt;  // fillet 1 m: stops before the arc
  }
  CHECK(stopped_mid == Approx(2.0).margin(0.05));
  CHECK((w.target(0).pos_ne - Eigen::Vector2d(10, 10)).norm() < 0.05);  // open route ends at the last point
  CHECK_FALSE(w.target(0).moving);
}

TEST_CASE("bad configuration is refused", "[sim][world]") {
  WorldConfig wc = small_world(3);
  TargetConfig tc;
  tc.route.kind = RouteKind::kWaypoints;
  (void)tc.route.waypoints.push_back({0, 0});
  (void)tc.route.waypoints.push_back({0, 0});
  (void)wc.targets.push_back(tc);
  World w;
  CHECK(w.build(wc) == WorldStatus::kBadConfig);
  WorldConfig wc2 = small_world(3);
  wc2.texel_m = std::nan("");
  CHECK(w.build(wc2) == WorldStatus::kBadConfig);
}

TEST_CASE("ground texture is deterministic per seed and textured", "[sim][world]") {
  World a, b, c;
  REQUIRE(a.build(small_world(7)) == WorldStatus::kOk);
  REQUIRE(b.build(small_world(7)) == WorldStatus::kOk);
  REQUIRE(c.build(small_world(8)) == WorldStatus::kOk);
  CHECK(cv::norm(a.ground_texture(), b.ground_texture(), cv::NORM_INF) == 0);
  CHECK(cv::norm(a.ground_texture(), c.ground_texture(), cv::NORM_L1) > 0);
  cv::Scalar mean, sd;
  cv::meanStdDev(a.ground_texture(), mean, sd);
  CHECK(sd[0] > 20);  // enough contrast for corners
  // Enough corners for KLT at several scales: the minimum eigenvalue map has many strong peaks.
  cv::Mat eig;
  cv::Mat crop = a.ground_texture()(cv::Rect(0, 0, 640, 480));
  cv::cornerMinEigenVal(crop, eig, 5);
  double mx;
  cv::minMaxLoc(eig, nullptr, &mx);
  CHECK(cv::countNonZero(eig > 0.05 * mx) > 2000);
}

TEST_CASE("occlusion ground truth: a target under a tree canopy is hidden from above", "[sim][world]") {
  WorldConfig wc = small_world(4);
  StructureConfig tree;
  tree.kind = StructureKind::kTree;
  tree.north_m = 10;
  tree.east_m = 0;
  tree.length_m = tree.width_m = 0.4;
  tree.height_m = 3;
  tree.canopy_radius_m = 3;
  (void)wc.structures.push_back(tree);
  TargetConfig tc;
  tc.kind = TargetKind::kPerson;
  tc.length_m = tc.width_m = 0.5;
  tc.height_m = 1.8;
  tc.route.kind = RouteKind::kStatic;
  tc.route.center_n_m = 10;
  tc.route.center_e_m = 1.0;
  (void)wc.targets.push_back(tc);
  tc.route.center_e_m = 12;
  (void)wc.targets.push_back(tc);
  World w;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  const Eigen::Vector3d eye(10, 0.5, -20);
  CHECK(w.visible_fraction(0, eye) == 0.0);
  CHECK(w.visible_fraction(1, eye) == 1.0);
  // Rangefinder ray straight down over the canopy hits it, not the ground.
  const double t = w.raycast(eye, Eigen::Vector3d(0, 0, 1), 100, true);
  CHECK(t == Approx(20 - (3 + 0.8 * 3 + 3)).margin(0.2));
  CHECK(w.raycast(Eigen::Vector3d(40, 40, -15), Eigen::Vector3d(0, 0, 1), 100, true) == Approx(15));
}

TEST_CASE("renderer: the ground lands where the camera model projects it (with distortion)", "[sim][render]") {
  World w;
  WorldConfig wc = small_world(5);
  wc.ground_size_m = 160;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  for (bool distorted : {false, true}) {
    Renderer r;
    REQUIRE(r.init(make_camera(distorted), CameraMount{}, 0.0, 1) == kestrel::algo::CameraStatus::kOk);
    const Eigen::Vector3d pos(1, -2, -15);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX()));
    RenderOptions o;
    o.noise_sigma = 0;
    r.render(w, pos, q, o);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ux(20, 620), uy(20, 460);
    double err = 0;
    int n = 0;
    for (int i = 0; i < 400; ++i) {
      // Pick a pixel, find its ground point by ray casting in the world, project it back.
      Eigen::Vector2d px0(ux(rng), uy(rng)), nrm;
      REQUIRE(r.camera().unproject(px0, nrm) == kestrel::algo::CameraStatus::kOk);
      Eigen::Matrix3d R_nc;
      Eigen::Vector3d c;
      r.camera_pose(pos, q, R_nc, c);
      const Eigen::Vector3d d = (R_nc * Eigen::Vector3d(nrm.x(), nrm.y(), 1)).normalized();
      const double t = w.raycast(c, d, 500, false);
      REQUIRE(t > 0);
      const Eigen::Vector3d X = c + t * d;
      Eigen::Vector2d eps, px;
      REQUIRE(r.project(X, pos, q, eps, px));
      CHECK((px - px0).norm() < 1e-6);
      // Rendered intensity at the (integer) pixel vs the texture at that pixel's ground point.
      const int xi = static_cast<int>(std::lround(px.x())), yi = static_cast<int>(std::lround(px.y()));
      Eigen::Vector2d nn;
      REQUIRE(r.camera().unproject(Eigen::Vector2d(xi, yi), nn) == kestrel::algo::CameraStatus::kOk);
      const Eigen::Vector3d d2 = (R_nc * Eigen::Vector3d(nn.x(), nn.y(), 1)).normalized();
      const Eigen::Vector3d X2 = c + w.raycast(c, d2, 500, false) * d2;
      const double u = (X2.y() - w.ground_origin_m()) / w.texel_m(), v = (X2.x() - w.ground_origin_m()) / w.texel_m();
      err += std::abs(bilinear(w.ground_texture(), u, v) - r.clean().at<std::uint8_t>(yi, xi));
      ++n;
    }
    CHECK(err / n < 1.0);
  }
}

TEST_CASE("renderer: a box covers the image region its projected corners span", "[sim][render]") {
  WorldConfig wc = small_world(6);
  wc.texture_contrast = 0;  // uniform ground
  StructureConfig b;
  b.north_m = 18;
  b.east_m = 3;
  b.yaw_rad = 0.3;
  b.length_m = 3;
  b.width_m = 2;
  b.height_m = 2.5;
  b.grey = 250;
  (void)wc.structures.push_back(b);
  World w;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  Renderer r;
  REQUIRE(r.init(make_camera(true), CameraMount{}, 0.0, 1) == kestrel::algo::CameraStatus::kOk);
  const Eigen::Vector3d pos(0, 0, -15);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  RenderOptions o;
  r.render(w, pos, q, o);
  const cv::Mat mask = (r.clean() != 118) & (r.clean() != w.config().sky_grey);
  const cv::Rect bb = cv::boundingRect(mask);
  std::array<Eigen::Vector3d, 8> c;
  w.structure_box(0).corners(c);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& X : c) {
    Eigen::Vector2d eps, px;
    REQUIRE(r.project(X, pos, q, eps, px));
    x0 = std::min(x0, px.x());
    x1 = std::max(x1, px.x());
    y0 = std::min(y0, px.y());
    y1 = std::max(y1, px.y());
  }
  REQUIRE(bb.area() > 100);
  CHECK(std::abs(bb.x - x0) < 2.5);
  CHECK(std::abs(bb.x + bb.width - 1 - x1) < 2.5);
  CHECK(std::abs(bb.y - y0) < 2.5);
  CHECK(std::abs(bb.y + bb.height - 1 - y1) < 2.5);
}

TEST_CASE("renderer: steady-state rendering does not allocate; noise has the set sigma", "[sim][render]") {
  cv::setNumThreads(0);
  WorldConfig wc = small_world(9);
  wc.texture_contrast = 0;
  TargetConfig tc;
  tc.route.kind = RouteKind::kSquare;
  tc.route.center_n_m = 25;
  tc.route.size_m = 10;
  (void)wc.targets.push_back(tc);
  World w;
  REQUIRE(w.build(wc) == WorldStatus::kOk);
  Renderer r;
  REQUIRE(r.init(make_camera(false), CameraMount{}, 3.0, 1) == kestrel::algo::CameraStatus::kOk);
  RenderOptions o;
  o.colour = true;
  const Eigen::Vector3d pos(0, 0, -15);
  r.render(w, pos, Eigen::Quaterniond::Identity(), o);
  REQUIRE_NO_ALLOC(for (int i = 0; i < 5; ++i) {
    w.step(0.1 * (i + 1), 0.1);
    r.render(w, pos, Eigen::Quaterniond::Identity(), o);
  });
  // Uniform ground patch, bottom rows: the spread is the sensor noise.
  cv::Mat diff;
  r.grey()(cv::Rect(0, 400, 640, 80)).convertTo(diff, CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  CHECK(sd[0] == Approx(3.0).margin(0.3));
  CHECK(mean[0] == Approx(118).margin(1.0));
}

TEST_CASE("scenario file: unknown and repeated keys are errors naming them", "[sim][scenario]") {
  const std::string path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/kestrel_bad_scenario.yaml";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    REQUIRE(f != nullptr);
    std::fputs("%YAML:1.0\n---\nname: bad\nduration_s: 10\nduration_s: 20\nseed: 1\nwobble: 3\n"
               "vehicle: { height_m: 15, height_m: 20 }\n", f);
    std::fclose(f);
  }
  Scenario sc;
  std::vector<std::string> errs;
  CHECK_FALSE(load_scenario(path, "/nonexistent", sc, errs));
  auto has = [&](const std::string& s) {
    for (const auto& e : errs)
      if (e.find(s) != std::string::npos) return true;
    return false;
  };
  INFO("errors: " << errs.size());
  CHECK(has("duration_s: given more than once"));
  CHECK(has("vehicle.height_m: given more than once"));
  CHECK(has("wobble: unknown key"));
  std::remove(path.c_str());
}

TEST_CASE("scenario file: a target that drives off the textured ground is an error naming it", "[sim][scenario]") {
  const std::string path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/kestrel_edge_scenario.yaml";
  auto write = [&](const char* size_m) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    REQUIRE(f != nullptr);
    std::fprintf(f,
                 "%%YAML:1.0\n---\nname: edge\nduration_s: 45\nseed: 1\nworld: { ground_size_m: 200 }\n"
                 "targets:\n  - name: car\n    followed: 1\n    route: { kind: line, center_n_m: 0, center_e_m: 0, "
                 "size_m: %s, heading_deg: 0, speed_m_s: 3, start_s: 8, loop: 0 }\n",
                 size_m);
    std::fclose(f);
  };
  auto has = [](const std::vector<std::string>& errs, const std::string& s) {
    for (const auto& e : errs)
      if (e.find(s) != std::string::npos) return true;
    return false;
  };
  {
    // 37 s at 3 m/s (from rest): the car ends 109 m north, past the 200 m ground's edge (100 m).
    write("150");
    Scenario sc;
    std::vector<std::string> errs;
    CHECK_FALSE(load_scenario(path, "/nonexistent", sc, errs));
    INFO((errs.empty() ? std::string("no error") : errs.front()));
    CHECK(has(errs, "targets[0] ('car'): reaches 109.2 m"));
    CHECK(has(errs, "ground ends at 100.0 m"));
  }
  {
    // A 60 m line ends 60 m north: inside the 70 m limit (100 m edge - 30 m view margin).
    write("60");
    Scenario sc;
    std::vector<std::string> errs;
    CHECK(load_scenario(path, "/nonexistent", sc, errs));
    CHECK(errs.empty());
  }
  std::remove(path.c_str());
}
