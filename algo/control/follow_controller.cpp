#include "algo/control/follow_controller.h"

#include <cmath>
#include <limits>

namespace kestrel::algo {

const char* to_string(SetpointReason r) {
  switch (r) {
    case SetpointReason::kFollowing: return "following";
    case SetpointReason::kIdle: return "idle";
    case SetpointReason::kNotInitialized: return "not initialized";
    case SetpointReason::kAcquiring: return "acquiring";
    case SetpointReason::kTargetLost: return "target lost";
    case SetpointReason::kTargetInvalid: return "target invalid";
    case SetpointReason::kTargetStale: return "target stale";
    case SetpointReason::kTargetBelowHorizon: return "target near horizon";
    case SetpointReason::kAttitudeInvalid: return "attitude invalid";
    case SetpointReason::kAttitudeStale: return "attitude stale";
    case SetpointReason::kHeightInvalid: return "height invalid";
    case SetpointReason::kHeightStale: return "height stale";
    case SetpointReason::kHeightTooLow: return "height too low";
    case SetpointReason::kTimeInvalid: return "time invalid";
    case SetpointReason::kAcquireTimeout: return "acquire timeout";
    case SetpointReason::kLostTimeout: return "lost timeout";
    case SetpointReason::kNonFiniteOutput: return "non-finite output";
  }
  return "?";
}

const char* to_string(FollowState s) {
  switch (s) {
    case FollowState::kIdle: return "idle";
    case FollowState::kAcquire: return "acquire";
    case FollowState::kFollow: return "follow";
    case FollowState::kLost: return "lost";
    case FollowState::kHold: return "hold";
  }
  return "?";
}

Eigen::Vector2f eps_d_for_image_point(const Eigen::Matrix3f& mount_r_cb, const Eigen::Vector2f& eps_c) {
  Eigen::Matrix3f r_hv;
  if (virtual_from_mount(mount_r_cb, r_hv) != VirtualFrameStatus::kOk) return {0, 0};
  const Eigen::Vector3f u = r_hv.transpose() * mount_r_cb.transpose() * Eigen::Vector3f(eps_c.x(), eps_c.y(), 1);
  if (!(u.z() > 1e-3f)) return {0, 0};
  return u.head<2>() / u.z();
}

namespace {
bool params_valid(const FollowParams& p) {
  const auto& pp = p.position;
  return pp.k1 > 0 && pp.k2 > 0 && std::isfinite(pp.k1) && std::isfinite(pp.k2) &&
                  pp.eps_d_v.allFinite() && pp.accel_max_mps2 > 0 && pp.vel_max_mps > 0 &&
                  pp.height_min_m > 0 && pp.closing_speed_max_mps > 0 && pp.autopilot_vel_tau_s >= 0 && pp.eps_v_max > 0 && p.heading.yaw_rate_max_rps > 0 &&
                  p.heading.k_yaw > 0 && pp.eps_d_rotation_ff >= 0 && pp.eps_d_rotation_ff <= 1 && p.heading.vel_tau_s >= 0 && p.height.accel.out_max > 0 &&
                  p.height.vel.out_max > 0 && p.attitude_max_age_s > 0 && p.height_max_age_s > 0 &&
                  p.target_max_age_s > 0 && p.dt_max_s > 0 && p.lost_timeout_s >= 0 && p.lost_continue_s >= 0 && std::isfinite(p.lost_continue_s) && p.lost_continue_after_s >= 0 && p.lost_continue_decay_s >= 0 && p.lost_continue_tau_s >= 0 && std::isfinite(p.lost_continue_tau_s) && p.lost_continue_tol_mps > 0 && p.coast_s >= 0 && std::isfinite(p.coast_s) &&
                  p.acquire_timeout_s >= 0 && pp.fd_tau_s > 0 && pp.fd_omega_rps > 0 && pp.fd_zeta > 0 &&
                  std::isfinite(pp.fd_omega_rps) && std::isfinite(pp.fd_zeta) &&
                  std::isfinite(pp.fd_meas_vel_tau_s) && pp.fd_meas_vel_tau_s >= 0;
}
}  // namespace

ControlStatus FollowController::retune(const FollowParams& p) {
  if (!init_) return ControlStatus::kInvalidArgument;
  return set_params(p);
}

ControlStatus FollowController::set_params(const FollowParams& p) {
  Eigen::Matrix3f r_hv;
  if (!params_valid(p) || virtual_from_mount(p.mount_r_cb, r_hv) != VirtualFrameStatus::kOk) {
    return ControlStatus::kInvalidArgument;
  }
  p_ = p;
  r_hv_ = r_hv;
  pos_.set_params(p.position);
  head_.set_params(p.heading);
  height_.set_params(p.height);
  observer_.set_params(p.position, p.dt_max_s);
  lost_continue_.set_params(p);
  return ControlStatus::kOk;
}

ControlStatus FollowController::init(const FollowParams& p) {
  if (set_params(p) != ControlStatus::kOk) {
    init_ = false;
    return ControlStatus::kInvalidArgument;
  }
  height_.reset();
  pos_.reset(Eigen::Vector3f::Zero());
  head_.reset(0.0f);
  st_ = FollowStatus{};
  st_.state = FollowState::kIdle;
  sp_ = Setpoint{};
  have_t_ = false;
  fresh_entry_ = true;
  observer_.reset();
  init_ = true;
  return ControlStatus::kOk;
}

void FollowController::enter(FollowState s, std::int64_t t_ns) {
  if (st_.state == FollowState::kFollow && s == FollowState::kLost) ++st_.losses;
  if (st_.state == FollowState::kLost && s == FollowState::kFollow) ++st_.reacquisitions;
  if (s == FollowState::kFollow) fresh_entry_ = true;
  st_.state = s;
  st_.state_since_ns = t_ns;
}

void FollowController::engage(std::int64_t t_ns) {
  if (!init_) return;
  if (st_.state == FollowState::kIdle || st_.state == FollowState::kHold) enter(FollowState::kAcquire, t_ns);
}

void FollowController::disengage(std::int64_t t_ns) {
  if (!init_) return;
  enter(FollowState::kIdle, t_ns);
}

const Setpoint& FollowController::hold(SetpointReason r, std::int64_t t_ns) {
  sp_ = Setpoint{};
  sp_.mode = SetpointMode::kHold;
  sp_.reason = r;
  sp_.state = st_.state;
  sp_.accel_valid = true;
  sp_.vel_valid = true;
  sp_.yaw_rate_valid = true;
  sp_.yaw_rate_rps = 0.0f;
  if (geo_ok_ && std::isfinite(geo_.yaw_rad)) {
    sp_.yaw_rad = wrap_pi(geo_.yaw_rad);
    sp_.yaw_valid = true;
  }
  sp_.target_id = 0;
  sp_.t_ns = t_ns;
  st_.reason = r;
  return sp_;
}

const Setpoint& FollowController::lost_command(SetpointReason r, std::int64_t t_ns) {
  Eigen::Vector2f v;
  if (r != SetpointReason::kTargetLost || !lost_continue_.velocity(age_s(t_ns, st_.state_since_ns), v))
    return hold(r, t_ns);
  hold(r, t_ns);  // the hold's fields (yaw, reason), then the velocity
  sp_.mode = SetpointMode::kVelocity;
  sp_.vel_ned = Eigen::Vector3f(v.x(), v.y(), 0.0f);
  sp_.accel_ned.setZero();
  return sp_;
}

bool FollowController::ground_velocity(const Eigen::Vector2f& eps_c, const Eigen::Vector2f& vel_c, float h,
                                       Eigen::Vector2f& vg_ne) const {
  Eigen::Vector2f ev0 = Eigen::Vector2f::Zero(), rate_v = Eigen::Vector2f::Zero();
  if (los_virtual(geo_.r_vc, Eigen::Vector3f::Zero(), eps_c, vel_c, ev0, rate_v, p_.position.min_depth) !=
      VirtualFrameStatus::kOk)
    return false;
  const Eigen::Vector3f vg = h * (geo_.r_nv * Eigen::Vector3f(rate_v.x(), rate_v.y(), 0.0f));
  if (!vg.allFinite() || !(vg.head<2>().norm() <= p_.position.fd_seed_max_mps)) return false;
  vg_ne = vg.head<2>();
  return true;
}

bool FollowController::finite_and_bounded(const Setpoint& s) const {
  if (!s.accel_ned.allFinite() || !s.vel_ned.allFinite() || !std::isfinite(s.yaw_rad) ||
      !std::isfinite(s.yaw_rate_rps))
    return false;
  const float tol = 1.0001f;
  if (s.accel_ned.head<2>().norm() > p_.position.accel_max_mps2 * tol) return false;
  if (s.vel_ned.head<2>().norm() > p_.position.vel_max_mps * tol) return false;
  if (std::fabs(s.accel_ned.z()) > p_.height.accel.out_max * tol) return false;
  if (std::fabs(s.vel_ned.z()) > p_.height.vel.out_max * tol) return false;
  if (std::fabs(s.yaw_rate_rps) > p_.heading.yaw_rate_max_rps * tol) return false;
  return true;
}

const Setpoint& FollowController::step(const TargetInput& target, const Attitude& att,
                                       const HeightSample& height, const VelocitySample* vel,
                                       std::int64_t t_ns) {
  if (!init_) {
    sp_ = Setpoint{};
    sp_.mode = SetpointMode::kHold;
    sp_.accel_valid = sp_.vel_valid = sp_.yaw_rate_valid = true;
    sp_.reason = SetpointReason::kNotInitialized;
    sp_.t_ns = t_ns;
    return sp_;
  }
  // --- time ---
  if (have_t_ && t_ns < t_last_) return hold(SetpointReason::kTimeInvalid, t_ns);
  float dt = have_t_ ? age_s(t_ns, t_last_) : 0.0f;
  const bool gap = have_t_ && dt > p_.dt_max_s;
  if (gap) dt = 0.0f;
  t_last_ = t_ns;
  have_t_ = true;
  const std::int64_t fut_ns = static_cast<std::int64_t>(p_.future_tolerance_s * 1e9f);

  // --- attitude ---
  SetpointReason fault = SetpointReason::kFollowing;
  geo_ok_ = false;
  if (!att.valid || att.t_ns > t_ns + fut_ns) {
    fault = SetpointReason::kAttitudeInvalid;
  } else if (age_s(t_ns, att.t_ns) > p_.attitude_max_age_s) {
    fault = SetpointReason::kAttitudeStale;
  } else if (compute_virtual_geometry(att, p_.mount_r_cb, r_hv_, geo_) != VirtualFrameStatus::kOk) {
    fault = SetpointReason::kAttitudeInvalid;
  } else {
    geo_ok_ = true;
    st_.yaw_rad = geo_.yaw_rad;
  }

  // --- height (always fed, so the filter is warm when following starts) ---
  const float tilt_cos = geo_ok_ ? std::cos(geo_.roll_rad) * std::cos(geo_.pitch_rad) : 1.0f;
  st_.height_sample = height_.update(height, tilt_cos, t_ns);
  if (fault == SetpointReason::kFollowing) {
    if (!height_.has_height())
      fault = SetpointReason::kHeightInvalid;
    else if (age_s(t_ns, height_.last_accepted_ns()) > p_.height_max_age_s)
      fault = SetpointReason::kHeightStale;
    else if (!(height_.height_m() >= p_.position.height_min_m))
      fault = SetpointReason::kHeightTooLow;
  }
  st_.height_m = height_.height_m();

  // --- target ---
  const TrackReport* tr = target.track;
  bool coasting = false;
  st_.coasting = false;
  Eigen::Vector2f eps_v = Eigen::Vector2f::Zero(), eps_dot_v = Eigen::Vector2f::Zero();
  Eigen::Vector2f eps_c = Eigen::Vector2f::Zero();  // the target's LOS now, camera frame
  if (fault == SetpointReason::kFollowing) {
    if (tr == nullptr) {
      fault = SetpointReason::kTargetLost;
    } else if (!tr->pos.allFinite() || !tr->vel.allFinite()) {
      fault = SetpointReason::kTargetInvalid;
    } else if (target.t_ns > t_ns + fut_ns || age_s(t_ns, target.t_ns) > p_.target_max_age_s) {
      fault = SetpointReason::kTargetStale;
    } else if (!tr->good &&
               (st_.state != FollowState::kFollow || !std::isfinite(tr->since_update_s) ||
                !(tr->since_update_s + std::fmax(0.0f, age_s(t_ns, target.t_ns)) <= p_.coast_s))) {
      // A coasting target: followed only while following, for at most coast_s.
      fault = SetpointReason::kTargetLost;
    } else {
      if (!tr->good) {
        coasting = true;
        st_.coast_age_s = tr->since_update_s + std::fmax(0.0f, age_s(t_ns, target.t_ns));
      }
      const float ta = std::fmax(0.0f, age_s(t_ns, target.t_ns));
      eps_c = tr->pos + tr->vel * ta;  // propagate to now
      Eigen::Vector2f rate_c = tr->vel;
      if (p_.position.rate_source == LosRateSource::kFiniteDiff) rate_c.setZero();
      if (los_virtual(geo_.r_vc, geo_.omega_cv_c, eps_c, rate_c, eps_v, eps_dot_v, p_.position.min_depth) !=
              VirtualFrameStatus::kOk ||
          !(eps_v.norm() <= p_.position.eps_v_max)) {
        fault = SetpointReason::kTargetBelowHorizon;
      } else {
        // Rate in a non-yawing frame: eps_dot^v + psi_dot e3 x eps^v.
        eps_dot_v += geo_.yaw_rate_rps * Eigen::Vector2f(-eps_v.y(), eps_v.x());
      }
    }
  }
  const Eigen::Vector3f* vmeas = nullptr;
  if (vel != nullptr && vel->valid && vel->vel_ned.allFinite() && vel->t_ns <= t_ns + fut_ns &&
      age_s(t_ns, vel->t_ns) <= p_.velocity_max_age_s)
    vmeas = &vel->vel_ned;
  const Eigen::Vector3f vc = vmeas != nullptr ? *vmeas : pos_.velocity_estimate();
  if (fault == SetpointReason::kFollowing && p_.position.rate_source == LosRateSource::kFiniteDiff) {
    // The target-velocity observer stage (target_velocity_observer.h) on the NED relative
    // position; eps_dot^v = R_v^n (v_t - v_c) / h.
    const float h = height_.height_m();
    const Eigen::Vector3f rel3 = h * (geo_.r_nv * Eigen::Vector3f(eps_v.x(), eps_v.y(), 1.0f));
    TargetVelocityObserver::Input in;
    in.id = tr->id;
    in.t_ns = t_ns;
    in.list_t_ns = target.t_ns;
    in.dt = dt;
    in.rel = rel3.head<2>();
    in.vc = vc.head<2>();
    in.coasting = coasting;
    in.meas_ok = !coasting && tr->meas_vel_valid && ground_velocity(eps_c, tr->meas_vel, h, in.meas);
    in.track_ok = ground_velocity(eps_c, tr->vel, h, in.track);
    observer_.update(in);
    const Eigen::Vector2f dv =
        observer_.velocity_ok() ? Eigen::Vector2f(observer_.velocity() - vc.head<2>()) : Eigen::Vector2f::Zero();
    const Eigen::Vector3f dv_v = geo_.r_nv.transpose() * Eigen::Vector3f(dv.x(), dv.y(), 0.0f);
    eps_dot_v = dv_v.head<2>() / h;
    if (observer_.filtered_position_ok()) {
      // The inverse of rel = h R_n^v (eps^v, 1) (R_n^v turns about the vertical only).
      const Eigen::Vector2f& rf = observer_.filtered_position();
      const Eigen::Vector3f ef = geo_.r_nv.transpose() * Eigen::Vector3f(rf.x(), rf.y(), h);
      eps_v = ef.head<2>() / h;
    }
  }
  st_.eps_v = eps_v;
  st_.eps_dot_v = eps_dot_v;

  // --- state machine ---
  switch (st_.state) {
    case FollowState::kIdle:
      return hold(SetpointReason::kIdle, t_ns);
    case FollowState::kHold:
      return hold(st_.reason == SetpointReason::kAcquireTimeout ? SetpointReason::kAcquireTimeout
                                                                 : SetpointReason::kLostTimeout,
                  t_ns);
    case FollowState::kAcquire:
      if (fault != SetpointReason::kFollowing) {
        if (age_s(t_ns, st_.state_since_ns) > p_.acquire_timeout_s) {
          enter(FollowState::kHold, t_ns);
          return hold(SetpointReason::kAcquireTimeout, t_ns);
        }
        return hold(fault == SetpointReason::kTargetLost ? SetpointReason::kAcquiring : fault, t_ns);
      }
      enter(FollowState::kFollow, t_ns);
      break;
    case FollowState::kLost:
      if (fault != SetpointReason::kFollowing) {
        if (age_s(t_ns, st_.state_since_ns) > p_.lost_timeout_s) {
          enter(FollowState::kHold, t_ns);
          return hold(SetpointReason::kLostTimeout, t_ns);
        }
        return lost_command(fault, t_ns);
      }
      enter(FollowState::kFollow, t_ns);
      break;
    case FollowState::kFollow:
      if (fault != SetpointReason::kFollowing) {
        enter(FollowState::kLost, t_ns);
        return lost_command(fault, t_ns);
      }
      break;
  }

  // --- follow: eqs. 15-19 + height PID ---
  if (fresh_entry_ || gap || st_.target_id != tr->id) {
    // New follow episode, new target, or a long gap: restart the integrators/filters.
    pos_.reset(vmeas != nullptr ? *vmeas : Eigen::Vector3f::Zero());
    head_.reset(geo_.yaw_rad);
    height_.reset_integrator();
    yaw_rate_ff_ = 0.0f;
    lost_continue_.restart(t_ns);
    fresh_entry_ = false;
  }
  st_.target_id = tr->id;
  st_.coasting = coasting;
  if (coasting) ++st_.coasts;
  const float h = height_.height_m();
  const float lambda = 1.0f / h;
  st_.lambda = lambda;
  st_.eps_err = eps_v - p_.position.eps_d_v;

  // eps_dot_v is the rate in a non-yawing frame (finite_diff, or the compensation above).
  PositionOutput po;
  Eigen::Vector2f rate_err = eps_dot_v;
  Eigen::Vector2f a_ff = Eigen::Vector2f::Zero();
  // The rotating-eps_d feedforward stage, on the heading law's last yaw-rate setpoint.
  eps_d_rotation_feedforward(p_.position.eps_d_rotation_ff, yaw_rate_ff_, p_.position.eps_d_v, h, rate_err, a_ff);
  pos_.step(eps_v, rate_err, lambda, geo_.r_nv, vmeas, dt, po, a_ff);
  st_.accel_saturated = po.accel_saturated;
  st_.vel_limited = po.vel_limited;

  // Target ground velocity (heading law input): v_t = v_c + R_n^v h (eps_dot^v + psi_dot e3 x eps^v).
  const Eigen::Vector2f& rate_nr = eps_dot_v;  // LOS rate in a non-yawing frame
  Eigen::Vector3f vt = vc + geo_.r_nv * (h * Eigen::Vector3f(rate_nr.x(), rate_nr.y(), 0.0f));
  if (p_.position.rate_source == LosRateSource::kFiniteDiff && p_.position.fd_filter == FdFilter::kAlphaBeta &&
      observer_.velocity_ok() && observer_.velocity_lp().allFinite())
    vt.head<2>() = observer_.velocity_lp();  // the heading law keeps the low-pass estimate (follow_params.h)
  vt.z() = 0.0f;
  HeadingOutput ho;
  if (coasting && p_.heading.hold_coasting)
    head_.hold(geo_.yaw_rad, ho);  // heading held on a coasting target (follow_params.h)
  else
    head_.step(vt, geo_.yaw_rad, dt, ho);
  st_.yaw_desired_rad = ho.yaw_desired_rad;
  yaw_rate_ff_ = std::isfinite(ho.yaw_rate_sp_rps) ? ho.yaw_rate_sp_rps : 0.0f;
  st_.course_valid = ho.course_valid;
  st_.v_target_ned = ho.v_target_ned;

  const bool vhold = st_.height_sample == HeightSampleStatus::kInvalid ||
                     st_.height_sample == HeightSampleStatus::kOutlier;
  const float up = height_.command(p_.output, dt, vhold);

  Setpoint s;
  s.state = st_.state;
  s.reason = SetpointReason::kFollowing;
  s.t_ns = t_ns;
  s.target_id = tr->id;
  if (p_.output == OutputMode::kAccel) {
    s.mode = SetpointMode::kAccel;
    s.accel_ned = Eigen::Vector3f(po.accel_ned.x(), po.accel_ned.y(), -up);
    s.accel_valid = true;
  } else {
    s.mode = SetpointMode::kVelocity;
    s.vel_ned = Eigen::Vector3f(po.vel_ned.x(), po.vel_ned.y(), -up);
    s.vel_valid = true;
  }
  s.yaw_rate_rps = ho.yaw_rate_sp_rps;
  s.yaw_rad = ho.yaw_sp_rad;
  s.yaw_rate_valid = true;  // the heading law's output; yaw_rad is informative only
  s.yaw_valid = false;
  if (!finite_and_bounded(s)) {
    enter(FollowState::kLost, t_ns);
    return hold(SetpointReason::kNonFiniteOutput, t_ns);
  }
  sp_ = s;
  st_.reason = SetpointReason::kFollowing;
  // The fly-on stage watches the position law's target velocity (the observer's) if it has one.
  lost_continue_.observe((p_.position.rate_source == LosRateSource::kFiniteDiff && observer_.velocity_ok())
                             ? observer_.velocity()
                             : Eigen::Vector2f(ho.v_target_ned),
                         dt, t_ns);
  return sp_;
}

}  // namespace kestrel::algo
