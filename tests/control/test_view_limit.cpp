// Keep-in-view acceleration limit (algo/control/view_limit.h): the predicted image position
// under the commanded tilt, checked against FollowSim's independent attitude and projection,
// and the closed loop of a target accelerating away from a hovering vehicle.
#include <catch2/catch.hpp>

#include <cmath>

#include "algo/control/follow_controller.h"
#include "algo/control/view_limit.h"
#include "tests/control/base_params.h"
#include "tests/control/follow_sim.h"

using namespace kestrel::algo;
using kestrel::test::FollowSim;
using kestrel::test::base_params;

namespace {

constexpr float kDt = 1.0f / 30.0f;

ViewParams view_params() {
  ViewParams v;
  v.keep_in_view = true;
  v.y_top = -0.525f;  // 4:3, 70 deg wide
  v.margin = 0.1f;
  return v;
}

// The target's normalized image position with the vehicle at the attitude FollowSim gives the
// acceleration a (its own construction, not view_limit.cpp's).
Eigen::Vector2f image_under(const FollowSim& sim, const Eigen::Vector2f& a) {
  const Eigen::Matrix3f r_nb = sim.attitude_from(Eigen::Vector3f(a.x(), a.y(), 0), sim.yaw);
  const Eigen::Vector3f pc = sim.r_cb * r_nb.transpose() * (sim.pt - sim.p);
  return pc.head<2>() / pc.z();
}

// A level vehicle at 15 m, yaw psi, the target on the image point (0, y_img).
FollowSim scene(float y_img, float psi) {
  FollowSim sim;
  sim.p = Eigen::Vector3f(0, 0, -15);
  sim.yaw = psi;
  sim.settle();
  const Eigen::Matrix3f r_cn = sim.r_cb * sim.r_nb.transpose();
  const Eigen::Vector3f ray = r_cn.transpose() * Eigen::Vector3f(0.0f, y_img, 1.0f);
  sim.pt = sim.p + ray * (15.0f / ray.z());
  return sim;
}

}  // namespace

TEST_CASE("view limit: the scaled acceleration puts the target on the margin, as FollowSim projects it") {
  const ViewParams vp = view_params();
  for (const float psi : {0.0f, 0.7f, -2.0f}) {
    const FollowSim sim = scene(-0.3f, psi);
    const ViewLimiter lim(vp, sim.pt - sim.p, psi, sim.r_cb);
    const Eigen::Vector2f fwd(std::cos(psi), std::sin(psi));
    // 1 m/s^2 forward (5.8 deg nose down) keeps -0.3 inside -0.425: not limited.
    REQUIRE(lim.scale(1.0f * fwd) == 1.0f);
    REQUIRE(image_under(sim, 1.0f * fwd).y() > vp.y_top + vp.margin);
    // 5 m/s^2 forward would lift it past the margin: scaled to the margin.
    const Eigen::Vector2f a = 5.0f * fwd;
    REQUIRE(image_under(sim, a).y() < vp.y_top + vp.margin - 0.05f);
    const float s = lim.scale(a);
    REQUIRE(s > 0.2f);
    REQUIRE(s < 1.0f);
    CHECK(image_under(sim, s * a).y() == Approx(vp.y_top + vp.margin).margin(1e-3));
    // Braking (nose up) moves the target down in the image: never limited here.
    REQUIRE(lim.scale(-5.0f * fwd) == 1.0f);
    // Sideways: the target moves sideways and turns little; 3 m/s^2 is not limited.
    REQUIRE(lim.scale(3.0f * Eigen::Vector2f(-fwd.y(), fwd.x())) == 1.0f);
    REQUIRE(lim.scale(-3.0f * Eigen::Vector2f(-fwd.y(), fwd.x())) == 1.0f);
  }
}

TEST_CASE("view limit: a target above the margin in level flight is not pushed further up; braking is never limited") {
  const ViewParams vp = view_params();
  const FollowSim sim = scene(-0.48f, 0.0f);  // between the margin (-0.425) and the edge
  const ViewLimiter lim(vp, sim.pt - sim.p, 0.0f, sim.r_cb);
  REQUIRE(lim.violation(Eigen::Vector2f::Zero()) == Approx(0.055f).margin(1e-3));
  REQUIRE(lim.scale(Eigen::Vector2f(3.0f, 0.0f)) < 1e-3f);  // forward: worse, refused
  REQUIRE(lim.scale(Eigen::Vector2f(-3.0f, 0.0f)) == 1.0f);  // braking brings it back: kept
  // A target near the bottom edge: braking hard would move it further down, and is not limited
  // (only the top edge is guarded; view_limit.h says why).
  const FollowSim low = scene(0.45f, 0.0f);
  REQUIRE(ViewLimiter(vp, low.pt - low.p, 0.0f, low.r_cb).scale(Eigen::Vector2f(-6.0f, 0.0f)) == 1.0f);
  REQUIRE(image_under(low, Eigen::Vector2f(-6.0f, 0.0f)).y() > 0.525f);
  // Off, or with an invalid line of sight: no limit.
  ViewParams off = vp;
  off.keep_in_view = false;
  REQUIRE(ViewLimiter(off, sim.pt - sim.p, 0.0f, sim.r_cb).scale(Eigen::Vector2f(3.0f, 0.0f)) == 1.0f);
  const Eigen::Vector3f nan3 = Eigen::Vector3f::Constant(std::nanf(""));
  REQUIRE(ViewLimiter(vp, nan3, 0.0f, sim.r_cb).scale(Eigen::Vector2f(3.0f, 0.0f)) == 1.0f);
  REQUIRE(ViewLimiter(vp, sim.pt - sim.p, 0.0f, sim.r_cb).scale(Eigen::Vector2f(std::nanf(""), 0.0f)) == 1.0f);
}

TEST_CASE("view limit, closed loop: a target accelerating away stays in the image with the limit, leaves it without") {
  // The target, on eps_d, drives off at 5 m/s^2 from a hovering vehicle; accel_max 8 m/s^2
  // (39 deg) lets eq. (15) pitch the camera past the top of a 4:3, 70-deg-wide image.
  auto run = [](bool keep, float& y_min_seen, int& lost_cycles) {
    FollowParams p = base_params();
    p.position.accel_max_mps2 = 8.0f;
    p.position.vel_max_mps = 15.0f;
    p.position.closing_speed_max_mps = 6.0f;
    p.height.height_sp_m = 15.0f;
    p.view = view_params();
    p.view.keep_in_view = keep;
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    sim.a_lim = 10.0f;
    sim.p = Eigen::Vector3f(0, 0, -15);
    sim.settle();
    sim.place_target(p.position.eps_d_v);
    c.engage(sim.t_ns);
    y_min_seen = 1.0f;
    lost_cycles = 0;
    std::uint32_t limited = 0;
    for (int i = 0; i < 240; ++i) {
      sim.vt.x() = std::fmin(12.0f, 5.0f * static_cast<float>(i) * kDt);
      kestrel::algo::TrackReport tr;
      const bool in = sim.track(tr) && std::fabs(tr.pos.x()) <= 0.7f && std::fabs(tr.pos.y()) <= 0.525f;
      if (in) y_min_seen = std::fmin(y_min_seen, tr.pos.y());
      else ++lost_cycles;
      const TargetInput ti{in ? &tr : nullptr, sim.t_ns};
      const VelocitySample vs = sim.velocity();
      const Setpoint& sp = c.step(ti, sim.attitude(), sim.height(), &vs, sim.t_ns);
      REQUIRE(sp.accel_ned.allFinite());
      sim.advance(sp, kDt);
      limited = c.status().view_limited_cycles;
    }
    return limited;
  };
  float y_on = 0, y_off = 0;
  int lost_on = 0, lost_off = 0;
  const std::uint32_t lim_on = run(true, y_on, lost_on);
  const std::uint32_t lim_off = run(false, y_off, lost_off);
  WARN("keep_in_view: highest image point " << y_on << ", cycles out of view " << lost_on << ", limited " << lim_on
                                            << "; off: " << y_off << ", " << lost_off);
  REQUIRE(lim_off == 0);
  REQUIRE(lim_on > 0);
  REQUIRE(lost_off > 0);   // without the limit the target leaves the image
  REQUIRE(lost_on == 0);   // with it, never
  REQUIRE(y_on >= -0.525f + 0.1f - 0.03f);  // and stays near the margin (attitude lag: 0.03)
}
