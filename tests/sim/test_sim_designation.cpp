// The simulated operator's designation (scenario `designate:`): the loader's parsing and its
// errors, the MAV_CMD_CAMERA_TRACK_RECTANGLE / TRACK_POINT it makes from a target's image
// truth, and end to end: the simulated FCU relays it over the UART, Kestrel's FcuProtocol +
// GcsProtocol (camera component) accept it and queue the ground command Kestrel acts on.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/gcs_protocol.h"
#include "hal/mavlink/messages_gcs.h"
#include "hal/sim/scenario.h"
#include "hal/sim/simulator.h"

using namespace kestrel::hal::sim;
namespace mv = kestrel::hal::mavlink;

namespace {

// A scenario file in a scratch folder: a car (followed) and a parked twin, plus `extra`.
std::string write_scenario(const std::string& name, const std::string& extra) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "kestrel_test_sim_designation";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (name + ".yaml")).string();
  std::ofstream f(path);
  f << "%YAML:1.0\n---\n"
       "duration_s: 20\n"
       "targets:\n"
       "  - { name: car, followed: 1, route: { kind: line, center_n_m: -20, size_m: 30, heading_deg: 0, start_s: 1, loop: 0 } }\n"
       "  - { name: twin, route: { kind: static, center_n_m: 5, center_e_m: 4 } }\n"
    << extra;
  return path;
}

bool has_error(const std::vector<std::string>& errs, const std::string& part) {
  for (const auto& e : errs)
    if (e.find(part) != std::string::npos) return true;
  return false;
}

TargetTruth truth_with_box(double x0, double y0, double x1, double y1) {
  TargetTruth t;
  t.in_front = t.in_image = t.drawn = true;
  t.box_min = Eigen::Vector2d(x0, y0);
  t.box_max = Eigen::Vector2d(x1, y1);
  t.eps_c = 0.5 * (t.box_min + t.box_max);
  return t;
}

}  // namespace

TEST_CASE("designate: the scenario key is parsed; bad entries are errors that name the key", "[sim][designate]") {
  Scenario sc;
  std::vector<std::string> errs;
  REQUIRE(load_scenario(write_scenario("designate_ok", "designate:\n  - { t: 4.0, as: rectangle }\n"
                                                         "  - { t: 9.5, target: 0, as: point }\n  - { t: 12 }\n"),
                        "", sc, errs));
  REQUIRE(sc.sim.designations.size() == 3);
  CHECK(sc.sim.designations[0].t_s == 4.0);
  CHECK(sc.sim.designations[0].target == -1);
  CHECK(sc.sim.designations[0].as == DesignateAs::kRectangle);
  CHECK(sc.sim.designations[1].t_s == 9.5);
  CHECK(sc.sim.designations[1].target == 0);
  CHECK(sc.sim.designations[1].as == DesignateAs::kPoint);
  CHECK(sc.sim.designations[2].as == DesignateAs::kRectangle);  // the default

  // No designate key: none (the scenarios without it run as before).
  REQUIRE(load_scenario(write_scenario("designate_none", ""), "", sc, errs));
  CHECK(sc.sim.designations.empty());

  CHECK_FALSE(load_scenario(write_scenario("designate_bad_as", "designate:\n  - { t: 4, as: circle }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate[0].as: unknown value 'circle' (expected rectangle|point)"));
  CHECK_FALSE(load_scenario(write_scenario("designate_no_t", "designate:\n  - { as: point }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate[0].t: missing"));
  CHECK_FALSE(load_scenario(write_scenario("designate_key", "designate:\n  - { t: 4, box: 1 }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate[0].box: unknown key"));
  CHECK_FALSE(load_scenario(write_scenario("designate_other", "designate:\n  - { t: 4, target: 1 }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate[0].target: 1 is not the followed target"));
  CHECK_FALSE(load_scenario(write_scenario("designate_order", "designate:\n  - { t: 4 }\n  - { t: 3 }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate[1].t: designations must be in time order"));
  CHECK_FALSE(load_scenario(write_scenario("designate_map", "designate: { t: 4 }\n"), "", sc, errs));
  CHECK(has_error(errs, "designate: expected a sequence"));
  CHECK_FALSE(load_scenario(write_scenario("designate_crit", "pass: { max_switches_to_other: -1 }\n"), "", sc, errs));
  CHECK(has_error(errs, "pass.max_switches_to_other"));
  REQUIRE(load_scenario(write_scenario("designate_crit_ok", "pass: { max_switches_to_other: 0 }\n"), "", sc, errs));
  CHECK(sc.pass.max_switches_to_other == 0);
}

TEST_CASE("designate: the command is TRACK_RECTANGLE around the image box or TRACK_POINT at the centre", "[sim][designate]") {
  kestrel::algo::CameraModel cam;
  REQUIRE(cam.init(kestrel::algo::intrinsics_from_hfov(640, 480, 70)) == kestrel::algo::CameraStatus::kOk);
  const auto& k = cam.intrinsics();
  const TargetTruth t = truth_with_box(-0.1, 0.05, 0.02, 0.12);
  const auto fx = [&](double x) { return static_cast<float>((k.fx * x + k.cx) / k.width); };
  const auto fy = [&](double y) { return static_cast<float>((k.fy * y + k.cy) / k.height); };

  mv::CommandLong c;
  REQUIRE(designation_command(DesignateAs::kRectangle, t, cam, 7, mv::kMavCompIdCamera, c));
  CHECK(c.command == mv::kMavCmdCameraTrackRectangle);
  CHECK(c.target_system == 7);
  CHECK(c.target_component == mv::kMavCompIdCamera);
  CHECK(c.confirmation == 0);
  CHECK(c.param1 == Approx(fx(-0.1)).margin(1e-6));
  CHECK(c.param2 == Approx(fy(0.05)).margin(1e-6));
  CHECK(c.param3 == Approx(fx(0.02)).margin(1e-6));
  CHECK(c.param4 == Approx(fy(0.12)).margin(1e-6));

  REQUIRE(designation_command(DesignateAs::kPoint, t, cam, 7, mv::kMavCompIdCamera, c));
  CHECK(c.command == mv::kMavCmdCameraTrackPoint);
  CHECK(c.param1 == Approx(fx(-0.04)).margin(1e-6));
  CHECK(c.param2 == Approx(fy(0.085)).margin(1e-6));

  // A box reaching out of the image is clipped to it (the operator drags inside the video).
  const TargetTruth edge = truth_with_box(0.6, 0.0, 0.9, 0.1);
  REQUIRE(designation_command(DesignateAs::kRectangle, edge, cam, 7, mv::kMavCompIdCamera, c));
  CHECK(c.param3 == 1.0f);

  // Not in the image, behind the camera, or hidden by a fault: nothing to designate.
  for (int which = 0; which < 3; ++which) {
    TargetTruth u = t;
    (which == 0 ? u.in_image : which == 1 ? u.in_front : u.drawn) = false;
    mv::CommandLong untouched;
    untouched.command = 1;
    CHECK_FALSE(designation_command(DesignateAs::kRectangle, u, cam, 7, mv::kMavCompIdCamera, untouched));
    CHECK(untouched.command == 1);
  }
}

TEST_CASE("designate: the FCU relays it to Kestrel's camera component, which queues the selection", "[sim][designate]") {
  for (const DesignateAs as : {DesignateAs::kRectangle, DesignateAs::kPoint}) {
    SimConfig cfg;
    cfg.seed = 3;
    cfg.world.seed = 3;
    cfg.world.ground_size_m = 100;
    cfg.world.texel_m = 0.08;
    TargetConfig car;
    car.followed = true;
    car.route.kind = RouteKind::kLine;
    car.route.center_n_m = 12;
    car.route.size_m = 30;
    car.route.start_s = 0.2;
    (void)cfg.world.targets.push_back(car);
    cfg.start_pos_ned = Eigen::Vector3d(0, 0, -15);
    (void)cfg.designations.push_back(Designation{1.5, -1, as});
    Simulator sim;
    REQUIRE(sim.init(cfg, nullptr));
    mv::FcuConfig fc;
    mv::FcuProtocol proto(sim.companion_link(), sim.clock(), fc);
    mv::GcsProtocol gcs(proto, sim.clock(), mv::GcsConfig{});
    TargetTruth at_send{};
    bool got = false;
    mv::GroundCommand g;
    std::int64_t t = 0;
    // One physics step (1 ms) at a time: the truth before the step is what the operator saw.
    for (int i = 0; i < 3000 && !got; ++i) {
      const TargetTruth before = sim.last_truth().targets[0];
      const std::uint32_t sent = sim.stats().designations_sent;
      t += 1'000'000;
      sim.clock().sleep_until_ns(t);
      if (sim.stats().designations_sent != sent) at_send = before;
      proto.poll_rx();
      proto.step_tx();
      gcs.step_tx();
      got = proto.pop_command(g);
    }
    REQUIRE(got);
    CHECK(sim.stats().designations_sent == 1);
    CHECK(sim.stats().designations_skipped == 0);
    CHECK(gcs.stats().commands_accepted == 1);
    CHECK(g.from_sysid == 255);
    CHECK(g.engage);
    CHECK(g.t_ns >= 1'500'000'000);
    mv::CommandLong want;
    REQUIRE(designation_command(as, at_send, sim.renderer().camera(), 1, mv::kMavCompIdCamera, want));
    if (as == DesignateAs::kRectangle) {
      CHECK(g.type == mv::GroundCommandType::kSelectInBox);
      CHECK(g.x01 == Approx(want.param1).margin(1e-6));
      CHECK(g.y01 == Approx(want.param2).margin(1e-6));
      CHECK(g.x1_01 == Approx(want.param3).margin(1e-6));
      CHECK(g.y1_01 == Approx(want.param4).margin(1e-6));
      CHECK(g.x1_01 > g.x01);
      CHECK(g.y1_01 > g.y01);
    } else {
      CHECK(g.type == mv::GroundCommandType::kSelectAtPoint);
      CHECK(g.x01 == Approx(want.param1).margin(1e-6));
      CHECK(g.y01 == Approx(want.param2).margin(1e-6));
    }
    // The car ahead of the vehicle is in the middle of the image, left to right.
    CHECK(g.x01 > 0.3f);
    CHECK(g.x01 < 0.7f);
  }
}

TEST_CASE("designate: a target out of the image is not designated (skipped)", "[sim][designate]") {
  SimConfig cfg;
  cfg.world.ground_size_m = 100;
  cfg.world.texel_m = 0.08;
  TargetConfig car;
  car.followed = true;
  car.route.kind = RouteKind::kStatic;
  car.route.center_n_m = -20;  // behind the vehicle, which looks north
  (void)cfg.world.targets.push_back(car);
  cfg.start_pos_ned = Eigen::Vector3d(0, 0, -15);
  (void)cfg.designations.push_back(Designation{0.5, -1, DesignateAs::kRectangle});
  Simulator sim;
  REQUIRE(sim.init(cfg, nullptr));
  sim.clock().sleep_until_ns(1'000'000'000);
  CHECK(sim.stats().designations_sent == 0);
  CHECK(sim.stats().designations_skipped == 1);
  CHECK(sim.fcu().stats().gcs_commands == 0);
}
