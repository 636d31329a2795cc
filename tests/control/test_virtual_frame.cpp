// Virtual camera frame: eq. (13) invariance to roll/pitch, eq. (14) against a finite
// difference, mount handling, and bad input.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "algo/control/follow_params.h"
#include "algo/control/virtual_frame.h"

using namespace kestrel::algo;

namespace {

Eigen::Matrix3f r_nb_from_euler(float roll, float pitch, float yaw) {
  return (Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(pitch, Eigen::Vector3f::UnitY()) *
          Eigen::AngleAxisf(roll, Eigen::Vector3f::UnitX()))
      .toRotationMatrix();
}

Attitude make_att(const Eigen::Matrix3f& r_nb, const Eigen::Vector3f& w = Eigen::Vector3f::Zero()) {
  Attitude a;
  a.q_nb = Eigen::Quaternionf(r_nb);
  a.rates_body = w;
  a.valid = true;
  return a;
}

}  // namespace

TEST_CASE("default 45-deg mount: optical axis forward-down, virtual frame x right / y back / z down") {
  const Eigen::Matrix3f r_cb = camera_mount_pitched_down(0.78539816f);
  const Eigen::Vector3f axis_b = r_cb.transpose() * Eigen::Vector3f(0, 0, 1);
  CHECK(axis_b.isApprox(Eigen::Vector3f(std::sqrt(0.5f), 0, std::sqrt(0.5f)), 1e-5f));
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(r_cb, r_hv) == VirtualFrameStatus::kOk);
  CHECK(r_hv.col(0).isApprox(Eigen::Vector3f(0, 1, 0), 1e-5f));
  CHECK(r_hv.col(1).isApprox(Eigen::Vector3f(-1, 0, 0), 1e-5f));
  CHECK(r_hv.col(2).isApprox(Eigen::Vector3f(0, 0, 1), 1e-5f));
  CHECK(std::fabs(r_hv.determinant() - 1.0f) < 1e-5f);
  // Target at the image centre in level flight is one height ahead: eps_d = (0, -1).
  const Eigen::Vector2f ed = eps_d_for_image_point(r_cb, Eigen::Vector2f::Zero());
  CHECK(ed.isApprox(Eigen::Vector2f(0, -1), 1e-5f));
  // A down-looking camera (90 deg) is its own virtual camera up to yaw.
  REQUIRE(virtual_from_mount(camera_mount_pitched_down(1.5707963f), r_hv) == VirtualFrameStatus::kOk);
  CHECK(std::fabs(r_hv.determinant() - 1.0f) < 1e-5f);
  // Not a rotation.
  Eigen::Matrix3f bad = Eigen::Matrix3f::Identity() * 2.0f;
  CHECK(virtual_from_mount(bad, r_hv) == VirtualFrameStatus::kInvalidArgument);
  bad(0, 0) = NAN;
  CHECK(virtual_from_mount(bad, r_hv) == VirtualFrameStatus::kInvalidArgument);
}

TEST_CASE("eq. 13: for a fixed geometry eps^v does not change with roll and pitch") {
  std::mt19937 rng(1301);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Eigen::Matrix3f r_cb = camera_mount_pitched_down(0.78539816f);
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(r_cb, r_hv) == VirtualFrameStatus::kOk);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const float yaw = 3.0f * u(rng);
    const float h = 10.0f + 5.0f * u(rng);
    // Target on the ground ahead of the vehicle (inside a wide field of view when level).
    const Eigen::Vector3f rel_h(h * (1.0f + 0.6f * u(rng)), h * 0.6f * u(rng), h);  // heading frame
    const Eigen::Vector3f rel_n = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) * rel_h;
    // Truth: the virtual LOS is the heading-frame LOS in virtual axes, independent of roll/pitch.
    const Eigen::Vector3f lv = r_hv.transpose() * rel_h;
    const Eigen::Vector2f truth = lv.head<2>() / lv.z();
    for (int k = 0; k < 5; ++k) {
      const float roll = 0.5f * u(rng), pitch = 0.5f * u(rng);
      const Eigen::Matrix3f r_nb = r_nb_from_euler(roll, pitch, yaw);
      const Eigen::Vector3f pc = r_cb * r_nb.transpose() * rel_n;
      if (pc.z() < 0.1f) continue;
      VirtualGeometry g;
      REQUIRE(compute_virtual_geometry(make_att(r_nb), r_cb, r_hv, g) == VirtualFrameStatus::kOk);
      CHECK(std::fabs(g.roll_rad - roll) < 1e-4f);
      CHECK(std::fabs(g.pitch_rad - pitch) < 1e-4f);
      Eigen::Vector2f ev, edv;
      REQUIRE(los_virtual(g.r_vc, g.omega_cv_c, pc.head<2>() / pc.z(), Eigen::Vector2f::Zero(), ev, edv) ==
              VirtualFrameStatus::kOk);
      CHECK((ev - truth).norm() < 1e-4f * (1.0f + truth.norm()));
      ++checked;
    }
  }
  REQUIRE(checked > 500);
}

TEST_CASE("eq. 14 matches a central finite difference of eq. 13 under rotation and image motion") {
  std::mt19937 rng(1401);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Eigen::Matrix3f r_cb = camera_mount_pitched_down(0.6f);
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(r_cb, r_hv) == VirtualFrameStatus::kOk);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d r0 = r_nb_from_euler(0.4f * u(rng), 0.4f * u(rng), 3.0f * u(rng)).cast<double>();
    const Eigen::Vector3d w(0.8 * u(rng), 0.8 * u(rng), 0.8 * u(rng));  // body rates
    const Eigen::Vector2d e0(0.4 * u(rng), 0.4 * u(rng)), ed(0.5 * u(rng), 0.5 * u(rng));
    auto at = [&](double t, Eigen::Vector2f& ev, Eigen::Vector2f& edv, bool& ok) {
      const Eigen::Matrix3d r = r0 * Eigen::AngleAxisd(w.norm() * t, w.normalized()).toRotationMatrix();
      Attitude a = make_att(r.cast<float>(), w.cast<float>());
      VirtualGeometry g;
      ok = compute_virtual_geometry(a, r_cb, r_hv, g) == VirtualFrameStatus::kOk;
      const Eigen::Vector2d e = e0 + ed * t;
      ok = ok && los_virtual(g.r_vc, g.omega_cv_c, e.cast<float>(), ed.cast<float>(), ev, edv) ==
                     VirtualFrameStatus::kOk;
    };
    const double dt = 1e-3;
    Eigen::Vector2f ev0, edv0, evp, edvp, evm, edvm;
    bool ok0, okp, okm;
    at(0.0, ev0, edv0, ok0);
    at(dt, evp, edvp, okp);
    at(-dt, evm, edvm, okm);
    if (!(ok0 && okp && okm)) continue;
    const Eigen::Vector2f fd = (evp - evm) / static_cast<float>(2 * dt);
    INFO("trial " << trial << " eq14 " << edv0.transpose() << " fd " << fd.transpose());
    CHECK((edv0 - fd).norm() < 2e-3f * (1.0f + fd.norm()));
  }
  // Ignoring omega_{c/v} would be visibly wrong: the test above can fail.
  {
    const Eigen::Matrix3f r = r_nb_from_euler(0.1f, 0.2f, 0.3f);
    Attitude a = make_att(r, Eigen::Vector3f(0.5f, 0.0f, 0.0f));
    VirtualGeometry g;
    REQUIRE(compute_virtual_geometry(a, r_cb, r_hv, g) == VirtualFrameStatus::kOk);
    Eigen::Vector2f ev, ew, en;
    REQUIRE(los_virtual(g.r_vc, g.omega_cv_c, {0.1f, 0.1f}, {0, 0}, ev, ew) == VirtualFrameStatus::kOk);
    REQUIRE(los_virtual(g.r_vc, Eigen::Vector3f::Zero(), {0.1f, 0.1f}, {0, 0}, ev, en) == VirtualFrameStatus::kOk);
    CHECK((ew - en).norm() > 0.1f);
  }
}

TEST_CASE("pure yaw rate does not enter omega_{c/v}") {
  const Eigen::Matrix3f r_cb = camera_mount_pitched_down(0.78539816f);
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(r_cb, r_hv) == VirtualFrameStatus::kOk);
  VirtualGeometry g;
  REQUIRE(compute_virtual_geometry(make_att(r_nb_from_euler(0, 0, 1.0f), Eigen::Vector3f(0, 0, 0.7f)), r_cb,
                                   r_hv, g) == VirtualFrameStatus::kOk);
  CHECK(g.omega_cv_c.norm() < 1e-5f);
  CHECK(std::fabs(g.yaw_rate_rps - 0.7f) < 1e-5f);
  CHECK(std::fabs(g.yaw_rad - 1.0f) < 1e-5f);
}

TEST_CASE("virtual frame rejects bad input without NaN out") {
  const Eigen::Matrix3f r_cb = camera_mount_pitched_down(0.78539816f);
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(r_cb, r_hv) == VirtualFrameStatus::kOk);
  VirtualGeometry g;
  Attitude a = make_att(Eigen::Matrix3f::Identity());
  a.q_nb.coeffs() << NAN, 0, 0, 1;
  CHECK(compute_virtual_geometry(a, r_cb, r_hv, g) == VirtualFrameStatus::kInvalidArgument);
  a = make_att(Eigen::Matrix3f::Identity(), Eigen::Vector3f(0, INFINITY, 0));
  CHECK(compute_virtual_geometry(a, r_cb, r_hv, g) == VirtualFrameStatus::kInvalidArgument);
  a = make_att(Eigen::Matrix3f::Identity());
  a.q_nb.coeffs() << 0, 0, 0, 0;
  CHECK(compute_virtual_geometry(a, r_cb, r_hv, g) == VirtualFrameStatus::kInvalidArgument);
  REQUIRE(compute_virtual_geometry(make_att(Eigen::Matrix3f::Identity()), r_cb, r_hv, g) == VirtualFrameStatus::kOk);
  Eigen::Vector2f ev(5, 5), edv(5, 5);
  CHECK(los_virtual(g.r_vc, g.omega_cv_c, {NAN, 0}, {0, 0}, ev, edv) == VirtualFrameStatus::kInvalidArgument);
  // Looking up at the sky: far above the camera's horizon (eps_y very negative for 45 deg).
  CHECK(los_virtual(g.r_vc, g.omega_cv_c, {0, -3.0f}, {0, 0}, ev, edv) == VirtualFrameStatus::kBelowHorizon);
}
