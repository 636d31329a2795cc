// Target-following controller: closed loop with a point-mass vehicle and a constant-velocity
// target (true geometry, no vision), heading after a 90-deg turn, failsafes, limits, NaN
// robustness and the allocation guard.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "algo/control/follow_controller.h"
#include "tests/control/base_params.h"
#include "tests/control/follow_sim.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;
using kestrel::test::FollowSim;
using kestrel::test::base_params;

namespace {


constexpr float kDt = 1.0f / 30.0f;

struct Limits {
  float a_h = 0, v_h = 0, a_z = 0, v_z = 0, yaw_rate = 0;
  bool finite = true;
  void add(const Setpoint& s) {
    finite = finite && s.accel_ned.allFinite() && s.vel_ned.allFinite() && std::isfinite(s.yaw_rad) &&
             std::isfinite(s.yaw_rate_rps);
    a_h = std::fmax(a_h, s.accel_ned.head<2>().norm());
    v_h = std::fmax(v_h, s.vel_ned.head<2>().norm());
    a_z = std::fmax(a_z, std::fabs(s.accel_ned.z()));
    v_z = std::fmax(v_z, std::fabs(s.vel_ned.z()));
    yaw_rate = std::fmax(yaw_rate, std::fabs(s.yaw_rate_rps));
  }
  void require_within(const FollowParams& p) const {
    REQUIRE(finite);
    REQUIRE(a_h <= p.position.accel_max_mps2 * 1.0001f);
    REQUIRE(v_h <= p.position.vel_max_mps * 1.0001f);
    REQUIRE(a_z <= p.height.accel.out_max * 1.0001f);
    REQUIRE(v_z <= p.height.vel.out_max * 1.0001f);
    REQUIRE(yaw_rate <= p.heading.yaw_rate_max_rps * 1.0001f);
  }
};

// One control cycle: measure, control, advance the simulation.
const Setpoint& cycle(FollowController& c, FollowSim& sim, bool with_vel = true, bool see = true) {
  TrackReport tr;
  const bool vis = see && sim.track(tr);
  TargetInput ti{vis ? &tr : nullptr, sim.t_ns};
  const VelocitySample vs = sim.velocity();
  const Setpoint& sp = c.step(ti, sim.attitude(), sim.height(), with_vel ? &vs : nullptr, sim.t_ns);
  sim.advance(sp, kDt);
  return sp;
}

// One step with the given track report (no vision model), then advance the simulation.
const Setpoint& step_with(FollowController& c, FollowSim& sim, const TrackReport& tr) {
  TargetInput ti{&tr, sim.t_ns};
  const VelocitySample vs = sim.velocity();
  const Setpoint& sp = c.step(ti, sim.attitude(), sim.height(), &vs, sim.t_ns);
  sim.advance(sp, kDt);
  return sp;
}

// Vehicle settled in hover, the target on eps_d moving at vt (the vehicle flying with it when
// `with_target`), following engaged. FollowSim settings (drag, limits) are set before.
void start_on_target(FollowController& c, FollowSim& sim, const FollowParams& p, const Eigen::Vector3f& vt,
                     bool with_target) {
  sim.settle();
  sim.place_target(p.position.eps_d_v);
  sim.vt = vt;
  if (with_target) sim.v = sim.vt;
  c.engage(sim.t_ns);
}

// The finite-difference observer with the given seed, engaged over a hovering vehicle on a
// target moving at vt.
void start_observer_hovering(FollowController& c, FollowSim& sim, FdSeed seed, const Eigen::Vector3f& vt) {
  FollowParams p = base_params();
  p.position.rate_source = LosRateSource::kFiniteDiff;
  p.position.fd_seed = seed;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  start_on_target(c, sim, p, vt, false);
}

// init, start_on_target with the vehicle flying with the target, then n follow cycles (each one
// an acceleration setpoint).
void follow_for(FollowController& c, FollowSim& sim, const FollowParams& p, const Eigen::Vector3f& vt, int n) {
  REQUIRE(c.init(p) == ControlStatus::kOk);
  start_on_target(c, sim, p, vt, true);
  for (int i = 0; i < n; ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
}

}  // namespace

TEST_CASE("closed loop: eps^v converges to eps_d within 10 s for k1, k2 in the documented range") {
  const float gains[][2] = {{0.8f, 0.8f}, {0.8f, 3.0f}, {3.0f, 0.8f}, {1.5f, 1.5f}, {3.0f, 3.0f}};
  const Eigen::Vector2f starts[] = {{0.4f, 0.3f}, {-0.5f, 0.2f}, {0.3f, -0.5f}, {-0.2f, -0.4f}, {0.0f, 0.6f}};
  const Eigen::Vector3f target_vel[] = {{2.0f, 1.0f, 0.0f}, {-1.0f, 2.5f, 0.0f}, {0.0f, 0.0f, 0.0f}};
  int runs = 0;
  for (const auto& k : gains) {
    for (std::size_t si = 0; si < std::size(starts); ++si) {
      for (int vel_mode = 0; vel_mode < 2; ++vel_mode) {
        FollowParams p = base_params();
        p.position.k1 = k[0];
        p.position.k2 = k[1];
        p.output = vel_mode ? OutputMode::kVelocity : OutputMode::kAccel;
        FollowController c;
        REQUIRE(c.init(p) == ControlStatus::kOk);
        FollowSim sim;
        sim.vt = target_vel[(si + static_cast<std::size_t>(vel_mode)) % 3];
        // Start roughly behind the target's course (the heading law's own transient after a
        // 90-deg turn is tested separately); a stationary target leaves the yaw held.
        const float course = sim.vt.norm() > 0 ? std::atan2(sim.vt.y(), sim.vt.x()) : 1.0f;
        sim.yaw = wrap_pi(course + 0.15f * (static_cast<float>(si) - 2.0f));
        sim.settle();
        sim.t_ns = 1'000'000'000;
        sim.place_target(p.position.eps_d_v + starts[si]);
        c.engage(sim.t_ns);
        Limits lim;
        float worst_late = 0.0f;
        const float tol = 0.01f * p.position.eps_d_v.norm() + 0.01f;
        for (int i = 0; i < 15 * 30; ++i) {
          const float t = static_cast<float>(i) * kDt;
          const Setpoint& sp = cycle(c, sim);
          lim.add(sp);
          REQUIRE(sp.mode != SetpointMode::kHold);
          if (t >= 10.0f) worst_late = std::fmax(worst_late, (sim.true_eps_v() - p.position.eps_d_v).norm());
        }
        INFO("k1 " << k[0] << " k2 " << k[1] << " start " << si << " vel_mode " << vel_mode
                   << " worst |eps - eps_d| after 10 s " << worst_late);
        CHECK(worst_late < tol);
        // The controller's own eps^v (eq. 13 on the simulated image) agrees with the truth.
        CHECK((c.status().eps_v - sim.true_eps_v()).norm() < 0.02f);
        lim.require_within(p);
        // Height held at the setpoint.
        CHECK(std::fabs(-sim.p.z() - p.height.height_sp_m) < 0.2f);
        ++runs;
      }
    }
  }
  REQUIRE(runs == 50);
}

TEST_CASE("closed loop without a vehicle-velocity input (integrated command) still converges") {
  FollowParams p = base_params();
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.place_target(p.position.eps_d_v + Eigen::Vector2f(0.3f, 0.3f));
  sim.vt = Eigen::Vector3f(1.5f, 0.5f, 0);
  c.engage(sim.t_ns);
  float worst = 0;
  for (int i = 0; i < 15 * 30; ++i) {
    cycle(c, sim, false);
    if (i >= 300) worst = std::fmax(worst, (sim.true_eps_v() - p.position.eps_d_v).norm());
  }
  CHECK(worst < 0.02f);
}

TEST_CASE("finite-difference LOS rate source also converges") {
  FollowParams p = base_params();
  p.position.rate_source = LosRateSource::kFiniteDiff;
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.place_target(p.position.eps_d_v + Eigen::Vector2f(-0.3f, 0.2f));
  sim.vt = Eigen::Vector3f(1.0f, -1.0f, 0);
  c.engage(sim.t_ns);
  float worst = 0;
  for (int i = 0; i < 15 * 30; ++i) {
    cycle(c, sim);
    if (i >= 300) worst = std::fmax(worst, (sim.true_eps_v() - p.position.eps_d_v).norm());
  }
  CHECK(worst < 0.02f);
}

TEST_CASE("finite-difference observer starts from the tracker's velocity, not a one-frame difference") {
  // Hovering vehicle, target at 2.2 m/s; the second measurement carries 0.01 (normalized,
  // ~0.2 m) of centroid noise, a typical per-frame figure. The relative-velocity estimate the
  // position law uses (|eps_dot^v| h) is compared with the truth.
  for (const FdSeed seed : {FdSeed::kDifference, FdSeed::kTrack, FdSeed::kVehicle}) {
    FollowController c;
    FollowSim sim;
    start_observer_hovering(c, sim, seed, Eigen::Vector3f(2.0f, 1.0f, 0));
    const float truth = sim.vt.norm();
    const float h = -sim.p.z();
    TrackReport tr;
    REQUIRE(sim.track(tr));
    step_with(c, sim, tr);
    REQUIRE(c.state() == FollowState::kFollow);
    const float first = c.status().eps_dot_v.norm() * h;
    REQUIRE(sim.track(tr));
    tr.pos.x() += 0.01f;
    step_with(c, sim, tr);
    const float second = c.status().eps_dot_v.norm() * h;
    INFO("seed " << static_cast<int>(seed) << ": |v_rel| first " << first << " second " << second << " truth " << truth);
    if (seed == FdSeed::kTrack) {
      CHECK(std::fabs(first - truth) < 0.1f * truth);
      CHECK(std::fabs(second - truth) < 0.5f);
    } else if (seed == FdSeed::kVehicle) {
      CHECK(first < 0.01f);               // zero relative velocity ...
      CHECK(second < 0.5f * truth);       // ... converging with fd_tau_s, no phantom
    } else {
      CHECK(first < 0.01f);               // no estimate yet
      CHECK(std::fabs(second - truth) > 2.0f);  // the one-frame difference: noise x 30 Hz
    }
  }
}

TEST_CASE("finite-difference observer seeded from the measurement's own velocity when the track's is wrong") {
  // A track born while its car starts from rest can carry a velocity R-RANSAC fitted to a
  // centroid that moved with its membership: here backwards. The measurement's own velocity
  // (the cluster's compensated flow, TrackReport::meas_vel) is the car's. Compared: the
  // filtered target velocity (the heading law's course) right after the seed.
  auto first_course = [](FdSeed seed, bool meas_valid) {
    FollowController c;
    FollowSim sim;
    start_observer_hovering(c, sim, seed, Eigen::Vector3f(2.0f, 1.0f, 0));
    TrackReport tr;
    REQUIRE(sim.track(tr));
    tr.meas_vel = tr.vel;
    tr.meas_vel_valid = meas_valid;
    tr.vel = -tr.vel;
    step_with(c, sim, tr);
    return Eigen::Vector2f(c.status().v_target_ned);
  };
  const Eigen::Vector2f vt(2.0f, 1.0f);
  CHECK((first_course(FdSeed::kMeasurement, true) - vt).norm() < 0.2f);
  CHECK((first_course(FdSeed::kTrack, true) + vt).norm() < 0.2f);        // the track's: backwards
  CHECK((first_course(FdSeed::kMeasurement, false) + vt).norm() < 0.2f);  // none measured: the track's
}

TEST_CASE("finite-difference observer holds its estimate while the followed track coasts") {
  {
    FollowParams p = base_params();
    p.position.rate_source = LosRateSource::kFiniteDiff;
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    start_on_target(c, sim, p, Eigen::Vector3f(2.0f, 0, 0), true);
    for (int i = 0; i < 4 * 30; ++i) cycle(c, sim);
    REQUIRE(c.state() == FollowState::kFollow);
    const Eigen::Vector2f before = c.status().eps_dot_v;
    // The track coasts (no measurement, 0.1-0.4 s old) and its prediction drifts sideways in
    // the image by 0.01 per frame, as a coasted track does while the vehicle rotates.
    float worst = 0;
    for (int i = 0; i < 8; ++i) {
      TrackReport tr;
      REQUIRE(sim.track(tr));
      tr.good = false;
      tr.since_update_s = 0.1f + 0.033f * static_cast<float>(i);
      tr.pos.x() += 0.01f * static_cast<float>(i + 1);
      step_with(c, sim, tr);
      REQUIRE(c.state() == FollowState::kFollow);
      REQUIRE(c.status().coasting);
      worst = std::fmax(worst, (c.status().eps_dot_v - before).norm());
    }
    INFO("largest change of eps_dot^v while coasting " << worst);
    CHECK(worst < 0.03f);  // only the vehicle's own velocity change
  }
}

TEST_CASE("alpha-beta observer: smaller setpoint steps on a noisy centroid, same steady error, tracks a velocity step") {
  // Target at a steady 3 m/s followed from behind; every measurement carries 0.01 (normalized)
  // of Gaussian centroid noise. The first-order low-pass (fd_tau 0.5 s) passes dt/(tau+dt) of
  // each one-frame difference (noise x 30 Hz) to the velocity estimate, and (k1+k2) h times
  // that to the acceleration setpoint; the alpha-beta filter rolls that noise off.
  struct Run {
    float step_rms = 0, mean_err = 0, vel_err_after_step = 0;
  };
  auto run = [](FdFilter f) {
    FollowParams p = base_params();
    p.position.rate_source = LosRateSource::kFiniteDiff;
    p.position.fd_tau_s = 0.5f;
    p.position.fd_filter = f;
    p.position.fd_omega_rps = 2.0f;
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    start_on_target(c, sim, p, Eigen::Vector3f(3.0f, 0, 0), true);
    std::mt19937 rng(5);
    std::normal_distribution<float> noise(0.0f, 0.01f);
    Run r;
    Eigen::Vector2f a_prev = Eigen::Vector2f::Zero(), err_sum = Eigen::Vector2f::Zero();
    Eigen::Vector2f dv_sum = Eigen::Vector2f::Zero();
    double sq = 0;
    int n = 0, n_dv = 0;
    for (int i = 0; i < 25 * 30; ++i) {
      if (i == 15 * 30) sim.vt = Eigen::Vector3f(3.0f, 1.5f, 0);  // the target turns and speeds up
      TrackReport tr;
      REQUIRE(sim.track(tr));
      tr.pos += Eigen::Vector2f(noise(rng), noise(rng));
      const Eigen::Vector2f a = step_with(c, sim, tr).accel_ned.head<2>();
      REQUIRE(c.state() == FollowState::kFollow);
      if (i >= 5 * 30 && i < 15 * 30) {
        sq += (a - a_prev).squaredNorm();
        ++n;
        err_sum += sim.true_eps_v() - p.position.eps_d_v;
      }
      a_prev = a;
      if (i >= 23 * 30) {
        // 8-10 s after the step: the estimated relative velocity (virtual frame, h eps_dot^v)
        // against the truth, averaged over the noise.
        dv_sum += c.status().eps_dot_v * -sim.p.z() - sim.to_virtual(sim.vt - sim.v);
        ++n_dv;
      }
    }
    r.step_rms = static_cast<float>(std::sqrt(sq / n));
    r.mean_err = (err_sum / static_cast<float>(n)).norm();
    r.vel_err_after_step = (dv_sum / static_cast<float>(n_dv)).norm();
    return r;
  };
  // The alpha-beta filter's velocity and its filtered position both roll the noise off (the
  // position law is given the filtered relative position): together at least 4x smaller steps.
  const Run lp = run(FdFilter::kLowPass);
  const Run ab = run(FdFilter::kAlphaBeta);
  INFO("per-frame setpoint step RMS (m/s^2): low-pass " << lp.step_rms << ", alpha-beta " << ab.step_rms
       << "; mean error " << lp.mean_err << " / " << ab.mean_err
       << "; mean relative-velocity error 8-10 s after the step " << lp.vel_err_after_step << " / "
       << ab.vel_err_after_step);
  CHECK(ab.step_rms < 0.25f * lp.step_rms);
  for (const Run& r : {lp, ab}) {
    CHECK(r.mean_err < 0.01f);
    CHECK(r.vel_err_after_step < 0.2f);
  }
}

TEST_CASE("alpha-beta observer: the heading law is given the low-pass estimate, updated beside it") {
  // The same noisy measurements (open loop: both controllers see the inputs of the first one's
  // closed loop) into a low-pass and an alpha-beta controller: the position laws differ, the
  // heading laws' target-velocity input is the same low-pass estimate.
  FollowParams pl = base_params(), pa = base_params();
  pl.position.rate_source = pa.position.rate_source = LosRateSource::kFiniteDiff;
  pl.position.fd_tau_s = pa.position.fd_tau_s = 0.5f;
  pa.position.fd_filter = FdFilter::kAlphaBeta;
  FollowController cl, ca;
  REQUIRE(cl.init(pl) == ControlStatus::kOk);
  REQUIRE(ca.init(pa) == ControlStatus::kOk);
  FollowSim sim;
  start_on_target(cl, sim, pl, Eigen::Vector3f(3.0f, 1.0f, 0), true);
  ca.engage(sim.t_ns);
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  float a_diff = 0, v_diff = 0;
  for (int i = 0; i < 10 * 30; ++i) {
    if (i == 5 * 30) sim.vt = Eigen::Vector3f(1.0f, 3.0f, 0);
    TrackReport tr;
    REQUIRE(sim.track(tr));
    tr.pos += Eigen::Vector2f(noise(rng), noise(rng));
    const TargetInput ti{&tr, sim.t_ns};
    const VelocitySample vs = sim.velocity();
    const Setpoint& sa = ca.step(ti, sim.attitude(), sim.height(), &vs, sim.t_ns);
    const Setpoint& sl = cl.step(ti, sim.attitude(), sim.height(), &vs, sim.t_ns);
    REQUIRE(ca.state() == FollowState::kFollow);
    a_diff = std::fmax(a_diff, (sa.accel_ned - sl.accel_ned).norm());
    v_diff = std::fmax(v_diff, (ca.status().v_target_ned - cl.status().v_target_ned).norm());
    sim.advance(sl, kDt);
  }
  INFO("largest setpoint difference " << a_diff << " m/s^2, heading input difference " << v_diff << " m/s");
  CHECK(a_diff > 0.5f);    // the position laws differ (the filters do) ...
  CHECK(v_diff < 1e-4f);   // ... the heading laws see the same estimate
}

TEST_CASE("heading: after the target turns 90 deg the yaw error is < 0.05 rad within 3 s; limits hold") {
  for (int dir = -1; dir <= 1; dir += 2) {
    FollowParams p = base_params();
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    start_on_target(c, sim, p, Eigen::Vector3f(3.0f, 0, 0), true);  // north
    Limits lim;
    for (int i = 0; i < 8 * 30; ++i) lim.add(cycle(c, sim));
    REQUIRE(std::fabs(wrap_pi(sim.yaw - 0.0f)) < 0.05f);
    // Turn 90 deg (east or west).
    sim.vt = Eigen::Vector3f(0, 3.0f * static_cast<float>(dir), 0);
    const float course = 1.5707963f * static_cast<float>(dir);
    float worst_after3 = 0, max_err = 0;
    for (int i = 0; i < 8 * 30; ++i) {
      const float t = static_cast<float>(i) * kDt;
      lim.add(cycle(c, sim));
      const float err = std::fabs(wrap_pi(sim.yaw - course));
      max_err = std::fmax(max_err, err);
      if (t >= 3.0f) worst_after3 = std::fmax(worst_after3, err);
    }
    INFO("dir " << dir << " worst yaw error after 3 s " << worst_after3);
    CHECK(max_err > 1.0f);  // the turn did happen
    CHECK(worst_after3 < 0.05f);
    CHECK(c.status().course_valid);
    lim.require_within(p);
    // The target stays in view (following continues) and is re-centred.
    CHECK(c.state() == FollowState::kFollow);
    CHECK((sim.true_eps_v() - p.position.eps_d_v).norm() < 0.05f);
  }
}

TEST_CASE("heading holds while the target is slow, and desired_attitude is right-handed (eqs. 16-19)") {
  Eigen::Matrix3f rd;
  REQUIRE(desired_attitude(Eigen::Vector3f(0, 2, 0.5f), rd));
  CHECK(rd.col(0).isApprox(Eigen::Vector3f(0, 1, 0), 1e-6f));
  CHECK(rd.col(2).isApprox(Eigen::Vector3f(0, 0, 1), 1e-6f));
  CHECK(std::fabs(rd.determinant() - 1.0f) < 1e-5f);
  CHECK_FALSE(desired_attitude(Eigen::Vector3f(0, 0, 3), rd));
  HeadingParams hp;
  HeadingController h;
  h.set_params(hp);
  h.reset(0.5f);
  HeadingOutput o;
  for (int i = 0; i < 100; ++i) h.step(Eigen::Vector3f(0.2f, -0.3f, 0), 0.5f, kDt, o);
  CHECK_FALSE(o.course_valid);
  CHECK(std::fabs(o.yaw_desired_rad - 0.5f) < 1e-6f);
  CHECK(o.yaw_rate_sp_rps == 0.0f);
  // Fast target to the south: yaw rate saturates, yaw setpoint slews at the limit.
  float prev = o.yaw_sp_rad;
  for (int i = 0; i < 90; ++i) {
    h.step(Eigen::Vector3f(-3.0f, 0, 0), 0.5f, kDt, o);
    CHECK(std::fabs(wrap_pi(o.yaw_sp_rad - prev)) <= hp.yaw_rate_max_rps * kDt * 1.001f);
    prev = o.yaw_sp_rad;
  }
  CHECK(o.course_valid);
  CHECK(std::fabs(std::fabs(o.yaw_desired_rad) - 3.14159265f) < 1e-3f);
  CHECK(std::fabs(o.yaw_rate_sp_rps) == Approx(hp.yaw_rate_max_rps));
}

TEST_CASE("position law signs (eq. 15, eps_ddot = -lambda a)") {
  // Target further ahead than desired (eps_y more negative, virtual y = back): accelerate
  // forward, i.e. a_y^v < 0; to the right (eps_x > 0): accelerate right.
  const Eigen::Vector2f a = position_law({0.2f, -1.3f}, {0, 0}, {0, -1}, 0.1f, 1.0f, 2.0f);
  CHECK(a.x() == Approx(10.0f * 2.0f * 0.2f));
  CHECK(a.y() == Approx(10.0f * 2.0f * -0.3f));
  const Eigen::Vector2f b = position_law({0, -1}, {0.1f, 0}, {0, -1}, 0.1f, 1.0f, 2.0f);
  CHECK(b.x() == Approx(10.0f * 3.0f * 0.1f));
  // In NED with yaw 0 the virtual y (back) maps to -north.
  PositionParams pp;
  PositionController pc;
  pc.set_params(pp);
  pc.reset(Eigen::Vector3f::Zero());
  Eigen::Matrix3f r_hv;
  REQUIRE(virtual_from_mount(camera_mount_pitched_down(0.78539816f), r_hv) == VirtualFrameStatus::kOk);
  PositionOutput o;
  pc.step({0, -1.1f}, {0, 0}, 0.1f, r_hv, nullptr, kDt, o);
  CHECK(o.accel_ned.x() > 0.0f);
  CHECK(std::fabs(o.accel_ned.y()) < 1e-6f);
  // Saturation and the velocity limit.
  pc.step({3.0f, -1.0f}, {0, 0}, 0.05f, r_hv, nullptr, kDt, o);
  CHECK(o.accel_saturated);
  CHECK(o.accel_ned.head<2>().norm() == Approx(pp.accel_max_mps2));
  const Eigen::Vector3f fast(0, pp.vel_max_mps + 1.0f, 0);  // over-speed to the east
  pc.step({3.0f, -1.0f}, {0, 0}, 0.05f, r_hv, &fast, kDt, o);
  CHECK(o.accel_ned.y() < 0.0f);  // brakes although eq. 15 asks for more speed east
  for (int i = 0; i < 1000; ++i) pc.step({3.0f, -1.0f}, {0, 0}, 0.05f, r_hv, nullptr, kDt, o);
  CHECK(o.vel_ned.head<2>().norm() <= pp.vel_max_mps * 1.0001f);
}

TEST_CASE("state machine: lost track gives hold in the same cycle, re-acquire, lost timeout -> hold") {
  FollowParams p = base_params();
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.place_target(p.position.eps_d_v + Eigen::Vector2f(0.1f, 0.1f));
  sim.vt = Eigen::Vector3f(1, 0, 0);
  // Idle before engage.
  CHECK(cycle(c, sim).reason == SetpointReason::kIdle);
  CHECK(c.setpoint().mode == SetpointMode::kHold);
  c.engage(sim.t_ns);
  // Acquire -> follow on the first valid target.
  CHECK(cycle(c, sim, true, false).reason == SetpointReason::kAcquiring);
  CHECK(c.state() == FollowState::kAcquire);
  for (int i = 0; i < 60; ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
  CHECK(c.state() == FollowState::kFollow);
  // Lost: hold in the same cycle.
  const Setpoint& s = cycle(c, sim, true, false);
  CHECK(s.mode == SetpointMode::kHold);
  CHECK(s.reason == SetpointReason::kTargetLost);
  CHECK(s.accel_ned.isZero());
  CHECK(s.vel_ned.isZero());
  CHECK(s.yaw_rate_rps == 0.0f);
  CHECK(s.accel_valid);
  CHECK(s.vel_valid);
  CHECK(c.state() == FollowState::kLost);
  for (int i = 0; i < 30; ++i) REQUIRE(cycle(c, sim, true, false).mode == SetpointMode::kHold);
  // Re-acquire.
  CHECK(cycle(c, sim).mode == SetpointMode::kAccel);
  CHECK(c.state() == FollowState::kFollow);
  CHECK(c.status().reacquisitions == 1u);
  CHECK(c.status().losses == 1u);
  // Lost for longer than the timeout -> hold, and stays there even when the target returns.
  for (int i = 0; i < static_cast<int>((p.lost_timeout_s + 0.2f) * 30); ++i) cycle(c, sim, true, false);
  CHECK(c.state() == FollowState::kHold);
  CHECK(c.setpoint().reason == SetpointReason::kLostTimeout);
  CHECK(cycle(c, sim).mode == SetpointMode::kHold);
  CHECK(c.state() == FollowState::kHold);
  // Engage again -> acquire -> follow.
  c.engage(sim.t_ns);
  CHECK(cycle(c, sim).mode == SetpointMode::kAccel);
  c.disengage(sim.t_ns);
  CHECK(cycle(c, sim).reason == SetpointReason::kIdle);
}

TEST_CASE("state machine: acquire timeout -> hold") {
  FollowParams p = base_params();
  p.acquire_timeout_s = 1.0f;
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  c.engage(sim.t_ns);
  for (int i = 0; i < 25; ++i) CHECK(cycle(c, sim, true, false).reason == SetpointReason::kAcquiring);
  for (int i = 0; i < 10; ++i) cycle(c, sim, true, false);
  CHECK(c.state() == FollowState::kHold);
  CHECK(c.setpoint().reason == SetpointReason::kAcquireTimeout);
}

TEST_CASE("failsafes: stale attitude, stale rangefinder, time going backwards -> hold") {
  FollowParams p = base_params();
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.t_ns = 5'000'000'000;
  sim.place_target(p.position.eps_d_v);
  c.engage(sim.t_ns);
  for (int i = 0; i < 30; ++i) cycle(c, sim);
  REQUIRE(c.state() == FollowState::kFollow);
  TrackReport tr;
  REQUIRE(sim.track(tr));
  const TargetInput ti{&tr, sim.t_ns};
  const VelocitySample vs = sim.velocity();
  // Stale attitude (older than the limit): hold in this cycle.
  Attitude att = sim.attitude();
  att.t_ns -= static_cast<std::int64_t>((p.attitude_max_age_s + 0.01f) * 1e9f);
  const Setpoint& s1 = c.step(ti, att, sim.height(), &vs, sim.t_ns);
  CHECK(s1.mode == SetpointMode::kHold);
  CHECK(s1.reason == SetpointReason::kAttitudeStale);
  CHECK(c.state() == FollowState::kLost);
  // Fresh again -> follow.
  sim.t_ns += 33'000'000;
  REQUIRE(sim.track(tr));
  const TargetInput ti2{&tr, sim.t_ns};
  CHECK(c.step(ti2, sim.attitude(), sim.height(), &vs, sim.t_ns).mode == SetpointMode::kAccel);
  // Attitude flagged invalid.
  att = sim.attitude();
  att.valid = false;
  CHECK(c.step(ti2, att, sim.height(), &vs, sim.t_ns).reason == SetpointReason::kAttitudeInvalid);
  // Rangefinder stops updating: follow continues briefly with a vertical hold, then hold.
  sim.t_ns += 33'000'000;
  CHECK(c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns).mode == SetpointMode::kAccel);
  const HeightSample frozen = sim.height();
  bool went_hold = false;
  float t_hold = 0;
  for (int i = 1; i <= 30 && !went_hold; ++i) {
    sim.t_ns += 33'333'333;
    REQUIRE(sim.track(tr));
    const Setpoint& s = c.step({&tr, sim.t_ns}, sim.attitude(), frozen, &vs, sim.t_ns);
    if (s.mode == SetpointMode::kHold) {
      CHECK(s.reason == SetpointReason::kHeightStale);
      went_hold = true;
      t_hold = static_cast<float>(i) / 30.0f;
    }
  }
  CHECK(went_hold);
  CHECK(t_hold <= p.height_max_age_s + 0.05f);
  // An invalid reading while the last accepted one is fresh: vertical hold (zero z command).
  sim.t_ns += 33'000'000;
  REQUIRE(sim.track(tr));
  CHECK(c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns).mode == SetpointMode::kAccel);
  sim.t_ns += 33'000'000;
  HeightSample bad = sim.height();
  bad.valid = false;
  const Setpoint& s3 = c.step({&tr, sim.t_ns}, sim.attitude(), bad, &vs, sim.t_ns);
  CHECK(s3.mode == SetpointMode::kAccel);
  CHECK(s3.accel_ned.z() == 0.0f);
  // Time going backwards.
  CHECK(c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns - 1).reason ==
        SetpointReason::kTimeInvalid);
  // Stale track list.
  sim.t_ns += 33'000'000;
  CHECK(c.step({&tr, sim.t_ns - 400'000'000}, sim.attitude(), sim.height(), &vs, sim.t_ns).reason ==
        SetpointReason::kTargetStale);
  // Too low for lambda = 1/h.
  sim.t_ns += 33'000'000;
  HeightSample low{0.5f, sim.t_ns, true};
  HeightController hc;  // (the controller's own filter would gate this as an outlier first)
  (void)hc;
  FollowController c2;
  REQUIRE(c2.init(p) == ControlStatus::kOk);
  c2.engage(sim.t_ns);
  CHECK(c2.step({&tr, sim.t_ns}, sim.attitude(), low, &vs, sim.t_ns).reason == SetpointReason::kHeightTooLow);
}

TEST_CASE("NaN / inf / garbage inputs: every setpoint is finite and within limits") {
  FollowParams p = base_params();
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  start_on_target(c, sim, p, Eigen::Vector3f(1, 1, 0), false);
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> pick(0, 9);
  const float bad_values[] = {NAN, INFINITY, -INFINITY, 1e30f, -1e30f, 0.0f};
  std::uniform_int_distribution<int> badv(0, 5);
  Limits lim;
  int holds = 0, follows = 0;
  for (int i = 0; i < 3000; ++i) {
    TrackReport tr;
    const bool vis = sim.track(tr);
    Attitude att = sim.attitude();
    HeightSample hs = sim.height();
    VelocitySample vs = sim.velocity();
    const float b = bad_values[badv(rng)];
    bool corrupt = true;
    switch (pick(rng)) {
      case 0: tr.pos.x() = b; break;
      case 1: tr.vel.y() = b; break;
      case 2: att.q_nb.coeffs()(badv(rng) % 4) = b; break;
      case 3: att.rates_body(badv(rng) % 3) = b; break;
      case 4: hs.height_m = b; break;
      case 5: vs.vel_ned(badv(rng) % 3) = b; break;
      default: corrupt = false; break;
    }
    const Setpoint& s = c.step({vis ? &tr : nullptr, sim.t_ns}, att, hs, &vs, sim.t_ns);
    lim.add(s);
    if (s.mode == SetpointMode::kHold) ++holds; else ++follows;
    // A non-finite target or attitude can never produce a follow command.
    if (corrupt && (!tr.pos.allFinite() || !tr.vel.allFinite() || !att.q_nb.coeffs().allFinite() ||
                    !att.rates_body.allFinite()))
      CHECK(s.mode == SetpointMode::kHold);
    sim.advance(s, kDt);
    if (c.state() == FollowState::kHold) c.engage(sim.t_ns);
  }
  lim.require_within(p);
  CHECK(holds > 100);
  CHECK(follows > 1000);
  CHECK(std::isfinite(sim.p.norm()));
}

TEST_CASE("init rejects bad parameters") {
  FollowController c;
  FollowParams p = base_params();
  p.position.k1 = 0.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  p.position.k2 = NAN;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  p.mount_r_cb(0, 0) = 3.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  p.position.fd_omega_rps = 0.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  p.position.fd_zeta = NAN;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  p.position.fd_tau_s = -1.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p = FollowParams{};
  CHECK(c.init(p) == ControlStatus::kOk);
  p.position.k1 = -1.0f;  // (leaves the controller uninitialised for the check below)
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  // An uninitialised controller still answers with a finite hold.
  const Setpoint& s = c.step({}, Attitude{}, HeightSample{}, nullptr, 0);
  CHECK(s.mode == SetpointMode::kHold);
  CHECK(s.reason == SetpointReason::kNotInitialized);
}

TEST_CASE("allocation guard: 10 000 control steps allocate nothing") {
  // mode 2: every option beyond the paper on, so that their paths run under the guard too.
  for (int mode = 0; mode < 3; ++mode) {
    FollowParams p = base_params();
    p.output = mode == 1 ? OutputMode::kVelocity : OutputMode::kAccel;
    p.position.rate_source = mode ? LosRateSource::kFiniteDiff : LosRateSource::kTrack;
    if (mode == 2) {
      p.position.fd_filter = FdFilter::kAlphaBeta;
      p.heading.hold_coasting = true;
      p.lost_continue_s = 3.0f;
      p.lost_continue_after_s = 4.0f;
      p.lost_continue_decay_s = 6.0f;
    }
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    sim.settle();
    sim.place_target(p.position.eps_d_v + Eigen::Vector2f(0.2f, 0.1f));
    sim.vt = Eigen::Vector3f(1.5f, 0.5f, 0);
    c.engage(sim.t_ns);
    int follows = 0, continued = 0;
    kestrel::test::AllocGuard g;
    for (int i = 0; i < 10000; ++i) {
      const bool see = (i % 500) < 450;  // lose the target now and then
      const Setpoint& s = cycle(c, sim, true, see);
      if (s.mode != SetpointMode::kHold) ++follows;
      if (s.reason == SetpointReason::kTargetLost && s.mode == SetpointMode::kVelocity) ++continued;
      if (c.state() == FollowState::kHold) c.engage(sim.t_ns);
    }
    const auto n = g.count();
    g.disarm();
    CHECK(n == 0u);
    CHECK(follows > 8000);
    if (mode == 2) CHECK(continued > 0);  // the ride-through ran under the guard
  }
}

TEST_CASE("coasting: a coasting target is followed with the law for <= coast_s, then lost (hold)") {
  FollowParams p = base_params();
  p.coast_s = 0.49f;
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.place_target(p.position.eps_d_v + Eigen::Vector2f(0.1f, 0.1f));
  sim.vt = Eigen::Vector3f(1, 0, 0);
  c.engage(sim.t_ns);
  for (int i = 0; i < 60; ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
  REQUIRE(c.state() == FollowState::kFollow);
  // The tracker coasts the track: same ID, not good, its last measurement ageing; the report
  // is the prediction (here the true position, as a perfect predictor would give).
  TrackReport tr;
  int coasted = 0;
  float coast_t = 0.0f;
  for (int i = 0; i < 40; ++i) {
    REQUIRE(sim.track(tr));
    tr.good = false;
    tr.since_update_s = coast_t;
    const VelocitySample vs = sim.velocity();
    const Setpoint& sp = c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns);
    if (coast_t <= p.coast_s) {
      // The normal law on the predicted target (not a hold), flagged as coasting.
      REQUIRE(sp.mode == SetpointMode::kAccel);
      REQUIRE(sp.reason == SetpointReason::kFollowing);
      REQUIRE(c.state() == FollowState::kFollow);
      REQUIRE(c.status().coasting);
      ++coasted;
    } else {
      // Beyond the grace: lost, hold in that same cycle.
      REQUIRE(sp.mode == SetpointMode::kHold);
      REQUIRE(sp.reason == SetpointReason::kTargetLost);
      REQUIRE(c.state() == FollowState::kLost);
      REQUIRE(sp.accel_ned.isZero());
      REQUIRE(sp.yaw_rate_rps == 0.0f);
    }
    sim.advance(sp, kDt);
    coast_t = static_cast<float>(i + 1) * kDt;
  }
  CHECK(coasted == static_cast<int>(std::floor(p.coast_s / kDt)) + 1);
  CHECK(c.status().losses == 1u);
  // A coasting report does not re-acquire (lost -> follow needs a good track) ...
  REQUIRE(sim.track(tr));
  tr.good = false;
  tr.since_update_s = 0.0f;
  const VelocitySample vs = sim.velocity();
  CHECK(c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns).mode == SetpointMode::kHold);
  CHECK(c.state() == FollowState::kLost);
  // ... a good one does.
  CHECK(cycle(c, sim).mode == SetpointMode::kAccel);
  CHECK(c.state() == FollowState::kFollow);
  CHECK(c.status().reacquisitions == 1u);
  CHECK_FALSE(c.status().coasting);
}

TEST_CASE("coasting: failsafes still hold in the same cycle; coast_s 0 = lost at once; no acquisition") {
  FollowParams p = base_params();
  FollowController c;
  REQUIRE(c.init(p) == ControlStatus::kOk);
  FollowSim sim;
  sim.settle();
  sim.place_target(p.position.eps_d_v);
  // Acquire does not start on a coasting target.
  c.engage(sim.t_ns);
  TrackReport tr;
  REQUIRE(sim.track(tr));
  tr.good = false;
  tr.since_update_s = 0.05f;
  VelocitySample vs = sim.velocity();
  CHECK(c.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns).reason == SetpointReason::kAcquiring);
  CHECK(c.state() == FollowState::kAcquire);
  for (int i = 0; i < 30; ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
  // Coasting, but the attitude is NaN / stale: hold in the same cycle.
  REQUIRE(sim.track(tr));
  tr.good = false;
  tr.since_update_s = 0.1f;
  Attitude bad = sim.attitude();
  bad.q_nb.coeffs().setConstant(std::numeric_limits<float>::quiet_NaN());
  vs = sim.velocity();
  const Setpoint& s1 = c.step({&tr, sim.t_ns}, bad, sim.height(), &vs, sim.t_ns);
  CHECK(s1.mode == SetpointMode::kHold);
  CHECK(s1.accel_ned.allFinite());
  sim.advance(s1, kDt);
  for (int i = 0; i < 10; ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
  REQUIRE(c.state() == FollowState::kFollow);
  Attitude stale = sim.attitude();
  stale.t_ns -= static_cast<std::int64_t>((p.attitude_max_age_s + 0.05f) * 1e9f);
  REQUIRE(sim.track(tr));
  tr.good = false;
  tr.since_update_s = 0.1f;
  CHECK(c.step({&tr, sim.t_ns}, stale, sim.height(), &vs, sim.t_ns).reason == SetpointReason::kAttitudeStale);
  // coast_s = 0: a coasting target is lost at once.
  FollowParams p0;
  p0.coast_s = 0.0f;
  FollowController c0;
  REQUIRE(c0.init(p0) == ControlStatus::kOk);
  c0.engage(sim.t_ns);
  for (int i = 0; i < 30; ++i) REQUIRE(cycle(c0, sim).mode == SetpointMode::kAccel);
  REQUIRE(sim.track(tr));
  tr.good = false;
  tr.since_update_s = 0.04f;
  vs = sim.velocity();
  CHECK(c0.step({&tr, sim.t_ns}, sim.attitude(), sim.height(), &vs, sim.t_ns).reason == SetpointReason::kTargetLost);
  CHECK(c0.state() == FollowState::kLost);
  FollowParams pn = base_params();
  pn.coast_s = -1.0f;
  CHECK(FollowController().init(pn) == ControlStatus::kInvalidArgument);
}

TEST_CASE("rotating eps_d feedforward: the LOS error through a 90-deg turn shrinks with eps_d_rotation_ff") {
  // The vehicle yaws at 0.3 rad/s onto the target's new course; the desired point one height
  // ahead circles the target. Without saturation (accel limits well above what the turn asks)
  // the full kinematic feedforward (1) removes most of the lag, 0.5 about half of it
  // (measured: 0.366 -> 0.179 -> 0.100 with the finite-difference rate source).
  auto worst_error = [](float ff, int dir, LosRateSource src) {
    FollowParams p = base_params();
    p.position.eps_d_rotation_ff = ff;
    p.position.rate_source = src;
    p.position.accel_max_mps2 = 12.0f;
    p.position.closing_speed_max_mps = 12.0f;
    p.position.vel_max_mps = 20.0f;
    p.heading.yaw_rate_max_rps = 0.3f;
    p.heading.k_yaw = 0.8f;
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    sim.a_lim = 20.0f;
    start_on_target(c, sim, p, Eigen::Vector3f(3.0f, 0, 0), true);
    for (int i = 0; i < 8 * 30; ++i) cycle(c, sim);
    sim.vt = Eigen::Vector3f(0, 3.0f * static_cast<float>(dir), 0);
    float worst = 0;
    for (int i = 0; i < 12 * 30; ++i) {
      cycle(c, sim);
      if (i > 45) worst = std::fmax(worst, (sim.true_eps_v() - p.position.eps_d_v).norm());  // after the course step
    }
    CHECK(c.state() == FollowState::kFollow);
    return worst;
  };
  for (const LosRateSource src : {LosRateSource::kTrack, LosRateSource::kFiniteDiff}) {
  for (int dir = -1; dir <= 1; dir += 2) {
    const float e0 = worst_error(0.0f, dir, src), e5 = worst_error(0.5f, dir, src), e10 = worst_error(1.0f, dir, src);
    INFO("source " << static_cast<int>(src) << " dir " << dir << ": worst |eps - eps_d| 1.5-12 s after the turn: ff 0 " << e0 << ", ff 0.5 " << e5 << ", ff 1 " << e10);
    CHECK(e5 < 0.6f * e0);
    CHECK(e10 < 0.35f * e0);
  }
  }
}

TEST_CASE("lost_continue_s: a lost target is flown after at its last velocity, then held; other faults hold at once") {
  for (const bool finite_diff : {false, true}) {
    FollowParams p = base_params();
    p.lost_continue_s = 2.0f;
    p.lost_timeout_s = 4.0f;
    p.height.height_sp_m = 10.0f;
    if (finite_diff) p.position.rate_source = LosRateSource::kFiniteDiff;
    FollowController c;
    FollowSim sim;
    follow_for(c, sim, p, Eigen::Vector3f(3, 1, 0), 150);
    // Hidden: velocity setpoints at the target's velocity for 2 s, yaw rate 0, no climb.
    int cont = 0, held = 0;
    for (int i = 0; i < 150; ++i) {
      const Setpoint& s = cycle(c, sim, true, /*see=*/false);
      REQUIRE(s.reason == (c.state() == FollowState::kHold ? SetpointReason::kLostTimeout : SetpointReason::kTargetLost));
      const float t_lost = static_cast<float>(i) * kDt;
      if (t_lost <= p.lost_continue_s - 1e-3f) {
        REQUIRE(s.mode == SetpointMode::kVelocity);
        REQUIRE((s.vel_ned - Eigen::Vector3f(3, 1, 0)).norm() < 0.15f);
        REQUIRE(s.yaw_rate_rps == 0.0f);
        ++cont;
      } else if (t_lost > p.lost_continue_s + 0.05f) {
        REQUIRE(s.mode == SetpointMode::kHold);
        REQUIRE(s.vel_ned.isZero());
        ++held;
      }
    }
    CHECK(cont >= 59);
    CHECK(held > 80);
    CHECK(c.state() == FollowState::kHold);  // lost_timeout_s
    // The vehicle kept flying with the target for those 2 s: it is still near it.
    CHECK((sim.p - sim.pt).head<2>().norm() < 20.0f);
  }
  // With lost_continue_decay_s the velocity decays as exp(-t / decay).
  {
    FollowParams p = base_params();
    p.lost_continue_s = 2.0f;
    p.lost_continue_decay_s = 1.0f;
    FollowController c;
    FollowSim sim;
    follow_for(c, sim, p, Eigen::Vector3f(3, 0, 0), 150);
    const float v0 = cycle(c, sim, true, false).vel_ned.x();
    for (int i = 1; i < 30; ++i) (void)cycle(c, sim, true, false);
    const Setpoint& s = cycle(c, sim, true, false);  // 1 s after the loss
    REQUIRE(s.mode == SetpointMode::kVelocity);
    CHECK(s.vel_ned.x() == Approx(v0 * std::exp(-1.0f)).epsilon(0.02));
  }
  // Not for faults of the vehicle's own inputs: a stale attitude while following holds at once.
  FollowParams p = base_params();
  p.lost_continue_s = 2.0f;
  FollowController c;
  FollowSim sim;
  follow_for(c, sim, p, Eigen::Vector3f(3, 0, 0), 60);
  TrackReport tr;
  REQUIRE(sim.track(tr));
  Attitude old = sim.attitude();
  old.t_ns -= 500'000'000;
  const Setpoint& s = c.step({&tr, sim.t_ns}, old, sim.height(), nullptr, sim.t_ns);
  CHECK(s.mode == SetpointMode::kHold);
  CHECK(s.reason == SetpointReason::kAttitudeStale);
  // A follow episode shorter than lost_continue_after_s (2 s): not an established track, hold.
  {
    FollowParams ps = base_params();
    ps.lost_continue_s = 2.0f;
    FollowController cs;
    FollowSim ss;
    follow_for(cs, ss, ps, Eigen::Vector3f(3, 0, 0), 45);  // 1.5 s
    CHECK(cycle(cs, ss, true, false).mode == SetpointMode::kHold);
  }
  // lost_continue_s 0 (the default): hold at once.
  FollowParams p0;
  FollowController c0;
  FollowSim sim0;
  follow_for(c0, sim0, p0, Eigen::Vector3f(3, 0, 0), 60);
  CHECK(cycle(c0, sim0, true, false).mode == SetpointMode::kHold);
  p0.lost_continue_s = NAN;
  CHECK(c0.init(p0) == ControlStatus::kInvalidArgument);
}

TEST_CASE("lost_continue_tau_s: a velocity estimate that just jumped is not flown; a steady one is, low-passed") {
  // steady_s of the target at (3, 0), then jump_s at (0, -3), then hidden.
  auto first_lost = [](float steady_s, float jump_s, bool finite_diff, float tau = 1.0f) {
    FollowParams p = base_params();
    p.lost_continue_s = 2.0f;
    p.lost_continue_tau_s = tau;
    p.lost_continue_tol_mps = 1.0f;
    if (finite_diff) p.position.rate_source = LosRateSource::kFiniteDiff;
    FollowController c;
    FollowSim sim;
    follow_for(c, sim, p, Eigen::Vector3f(3, 0, 0), static_cast<int>(steady_s / kDt));
    sim.vt = Eigen::Vector3f(0, -3, 0);
    for (int i = 0; i < static_cast<int>(jump_s / kDt); ++i) REQUIRE(cycle(c, sim).mode == SetpointMode::kAccel);
    return cycle(c, sim, true, /*see=*/false);
  };
  for (const bool fd : {false, true}) {
    // Steady: flown at the low-passed estimate, the target's velocity.
    const Setpoint s = first_lost(5.0f, 0.0f, fd);
    REQUIRE(s.mode == SetpointMode::kVelocity);
    CHECK((s.vel_ned - Eigen::Vector3f(3, 0, 0)).norm() < 0.3f);
    // 0.3 s after a 4.2 m/s jump of the estimate: held.
    const Setpoint j = first_lost(5.0f, 0.3f, fd);
    CHECK(j.mode == SetpointMode::kHold);
    CHECK(j.reason == SetpointReason::kTargetLost);
    // Steady again at the new velocity for long enough: flown again, at the new velocity.
    const Setpoint r = first_lost(5.0f, 4.0f, fd);
    REQUIRE(r.mode == SetpointMode::kVelocity);
    CHECK((r.vel_ned - Eigen::Vector3f(0, -3, 0)).norm() < 0.5f);
  }
  // Without the check (tau 0) the jumped estimate is flown.
  CHECK(first_lost(5.0f, 0.3f, false, 0.0f).mode == SetpointMode::kVelocity);
  FollowParams p = base_params();
  FollowController c;
  p.lost_continue_tau_s = -1.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
  p.lost_continue_tau_s = 1.0f;
  p.lost_continue_tol_mps = 0.0f;
  CHECK(c.init(p) == ControlStatus::kInvalidArgument);
}

TEST_CASE("heading.hold_coasting: the heading is held while the followed target coasts") {
  auto run = [](bool hold) {
    FollowParams p = base_params();
    p.heading.hold_coasting = hold;
    p.coast_s = 1.0f;
    FollowController c;
    FollowSim sim;
    follow_for(c, sim, p, Eigen::Vector3f(3, 0, 0), 90);
    // The target turns 90 deg while the tracker only predicts it (coasting reports).
    sim.vt = Eigen::Vector3f(0, 3, 0);
    float max_rate = 0.0f;
    for (int i = 0; i < 25; ++i) {
      TrackReport tr;
      REQUIRE(sim.track(tr));
      tr.good = false;
      tr.since_update_s = static_cast<float>(i) * kDt;
      const Setpoint& sp = step_with(c, sim, tr);
      REQUIRE(sp.mode == SetpointMode::kAccel);
      REQUIRE(c.status().coasting);
      max_rate = std::fmax(max_rate, std::fabs(sp.yaw_rate_rps));
    }
    // Measured again: the heading law resumes.
    float rate_after = 0.0f;
    for (int i = 0; i < 30; ++i) rate_after = std::fmax(rate_after, std::fabs(cycle(c, sim).yaw_rate_rps));
    return std::make_pair(max_rate, rate_after);
  };
  const auto [held, held_after] = run(true);
  CHECK(held == 0.0f);
  CHECK(run(false).first > 0.1f);
  CHECK(held_after > 0.1f);
}

TEST_CASE("observer: the measurement's own velocity corrects it, a turn is picked up faster, bad ones are ignored") {
  // Target at 3 m/s followed from behind with 0.01 of centroid noise per frame; at 15 s it turns
  // by 90 deg. The measurement also carries the target's ground-relative image velocity (what
  // the clusters' compensated flow measures), with its own noise. Relative-velocity error of
  // the estimate (h eps_dot^v against the truth, virtual frame) 0.3-1.0 s after the turn.
  auto run = [](float tau, int bad) {
    FollowParams p = base_params();
    p.position.rate_source = LosRateSource::kFiniteDiff;
    p.position.fd_filter = FdFilter::kAlphaBeta;
    p.position.fd_omega_rps = 2.0f;
    p.position.fd_meas_vel_tau_s = tau;
    FollowController c;
    REQUIRE(c.init(p) == ControlStatus::kOk);
    FollowSim sim;
    start_on_target(c, sim, p, Eigen::Vector3f(3.0f, 0, 0), true);
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.0f, 0.01f), vnoise(0.0f, 0.005f);
    double sq = 0;
    int n = 0;
    for (int i = 0; i < 17 * 30; ++i) {
      if (i == 15 * 30) sim.vt = Eigen::Vector3f(0, 3.0f, 0);
      TrackReport tr;
      REQUIRE(sim.track(tr));
      tr.pos += Eigen::Vector2f(noise(rng), noise(rng));
      // The ground-relative image velocity of the target: its own motion only.
      const Eigen::Matrix3f r_cn = sim.r_cb * sim.r_nb.transpose();
      const Eigen::Vector3f pc = r_cn * (sim.pt - sim.p), pd = r_cn * sim.vt;
      tr.meas_vel = (pd.head<2>() - (pc.head<2>() / pc.z()) * pd.z()) / pc.z() + Eigen::Vector2f(vnoise(rng), vnoise(rng));
      tr.meas_vel_valid = true;
      if (bad == 1) tr.meas_vel = Eigen::Vector2f(std::numeric_limits<float>::quiet_NaN(), 0.0f);
      if (bad == 2) tr.meas_vel *= 100.0f;  // ~60 m/s: above fd_seed_max_mps
      if (bad == 3 && i % 2 == 1) tr.meas_vel_valid = false;  // every other frame without one
      const Setpoint& sp = step_with(c, sim, tr);
      REQUIRE(c.state() == FollowState::kFollow);
      REQUIRE(sp.accel_ned.allFinite());
      if (i >= 15 * 30 + 9 && i < 16 * 30) {
        sq += (c.status().eps_dot_v * -sim.p.z() - sim.to_virtual(sim.vt - sim.v)).squaredNorm();
        ++n;
      }
    }
    return static_cast<float>(std::sqrt(sq / n));
  };
  for (const float bad_tau : {-0.1f, std::numeric_limits<float>::quiet_NaN()}) {
    FollowParams p = base_params();
    p.position.fd_meas_vel_tau_s = bad_tau;
    FollowController c;
    CHECK(c.init(p) != ControlStatus::kOk);
  }
  const float off = run(0.0f, 0), on = run(0.1f, 0), half = run(0.1f, 3);
  const float nan = run(0.1f, 1), huge = run(0.1f, 2);
  INFO("relative-velocity RMS error 0.3-1 s after the turn (m/s): off " << off << ", on " << on << ", on every other frame "
       << half << ", NaN " << nan << ", too fast " << huge);
  CHECK(on < 0.5f * off);
  CHECK(half < 0.7f * off);
  CHECK(nan == Approx(off).epsilon(1e-6));   // ignored: the same run as off
  CHECK(huge == Approx(off).epsilon(1e-6));
}
