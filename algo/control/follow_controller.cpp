#include "algo/control/follow_controller.h"

#include <cmath>
#include <limits>

namespace kestrel::algo {
namespace {

constexpr float kNs = 1e-9f;

float age_s(std::int64_t now, std::int64_t then) { return kNs * static_cast<float>(now - then); }

}  // namespace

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
  fd_have_ = false;
  fd_mv_t_ = 0;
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
  const float t_lost = age_s(t_ns, st_.state_since_ns);
  if (r != SetpointReason::kTargetLost || !continue_ok_ || !(p_.lost_continue_s > 0.0f) || !(t_lost <= p_.lost_continue_s))
    return hold(r, t_ns);
  hold(r, t_ns);  // the hold's fields (yaw, reason), then the velocity
  sp_.mode = SetpointMode::kVelocity;
  const float k = p_.lost_continue_decay_s > 0.0f ? std::exp(-t_lost / p_.lost_continue_decay_s) : 1.0f;
  sp_.vel_ned = Eigen::Vector3f(k * continue_vel_.x(), k * continue_vel_.y(), 0.0f);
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
    // Target-velocity observer on the NED relative position (yaw-free by construction).
    const float h = height_.height_m();
    const Eigen::Vector3f rel3 = h * (geo_.r_nv * Eigen::Vector3f(eps_v.x(), eps_v.y(), 1.0f));
    const Eigen::Vector2f rel = rel3.head<2>();
    const bool same = fd_have_ && fd_id_ == tr->id && t_ns > fd_t_ && age_s(t_ns, fd_t_) <= p_.dt_max_s;
    const bool hold_fd = coasting && fd_vt_ok_ && fd_have_ && fd_id_ == tr->id;
    bool ab_step = false;
    if (hold_fd) {
      // A coasting track is a prediction, not a measurement: its position drifts with the
      // vehicle's own rotation (a stopped car's coasted track seems to move). Hold the
      // estimate; the observer resumes on the next measured position.
    } else if (same) {
      const float hdt = age_s(t_ns, fd_t_);
      const Eigen::Vector2f vt_raw = vc.head<2>() + (rel - fd_rel_) / hdt;
      if (fd_vt_ok_) {
        // The low-pass estimate: the observer in kLowPass, the heading law's input in both.
        fd_vt_lp_ += (hdt / (p_.position.fd_tau_s + hdt)) * (vt_raw - fd_vt_lp_);
        if (p_.position.fd_filter == FdFilter::kAlphaBeta) {
          // Predict with the vehicle velocity as known input, correct by the innovation.
          const float w = p_.position.fd_omega_rps;
          const float ga = std::fmin(1.0f, 2.0f * p_.position.fd_zeta * w * hdt);
          const float gb = std::fmin(1.0f, w * w * hdt * hdt);
          const Eigen::Vector2f pred = fd_rel_f_ + (fd_vt_ - vc.head<2>()) * hdt;
          const Eigen::Vector2f r = rel - pred;
          fd_rel_f_ = pred + ga * r;
          fd_vt_ += (gb / hdt) * r;
          ab_step = true;
        } else {
          fd_vt_ = fd_vt_lp_;
        }
      } else {
        fd_vt_ = vt_raw;
        fd_vt_lp_ = fd_vt_;
        fd_vt_ok_ = true;
      }
    } else if (!(fd_have_ && fd_id_ == tr->id && t_ns == fd_t_)) {
      // New episode: the seed (follow_params.h, fd_seed); kDifference starts from the first
      // one-frame difference on the next step.
      fd_vt_ok_ = false;
      if (p_.position.fd_seed == FdSeed::kVehicle) {
        fd_vt_ = vc.head<2>();
        fd_vt_ok_ = vc.head<2>().allFinite();
      } else if (p_.position.fd_seed == FdSeed::kTrack || p_.position.fd_seed == FdSeed::kMeasurement) {
        Eigen::Vector2f vg;
        const bool from_meas = p_.position.fd_seed == FdSeed::kMeasurement && !coasting && tr->meas_vel_valid &&
                               ground_velocity(eps_c, tr->meas_vel, h, vg);
        if (from_meas || ground_velocity(eps_c, tr->vel, h, vg)) {
          fd_vt_ = vg;
          fd_vt_ok_ = true;
        }
      }
      fd_vt_lp_ = fd_vt_;  // both estimates start from the seed
    }
    // The measurement's own velocity corrects both estimates (follow_params.h, fd_meas_vel_tau_s).
    // Once per track list (the control loop may run twice on one).
    Eigen::Vector2f vgm;
    if (p_.position.fd_meas_vel_tau_s > 0.0f && !coasting && fd_vt_ok_ && tr->meas_vel_valid &&
        target.t_ns > fd_mv_t_ && ground_velocity(eps_c, tr->meas_vel, h, vgm)) {
      const float mdt = fd_mv_t_ > 0 ? std::fmin(age_s(target.t_ns, fd_mv_t_), p_.dt_max_s) : dt;
      const float k = mdt / (p_.position.fd_meas_vel_tau_s + mdt);
      fd_vt_ += k * (vgm - fd_vt_);
      fd_vt_lp_ += k * (vgm - fd_vt_lp_);
      fd_mv_t_ = target.t_ns;
    }
    if (!hold_fd) {
      if (!ab_step) fd_rel_f_ = rel;  // the alpha-beta filter starts on the measurement
      fd_have_ = true;
      fd_id_ = tr->id;
      fd_rel_ = rel;
      fd_t_ = t_ns;
    }
    const Eigen::Vector2f dv = fd_vt_ok_ ? Eigen::Vector2f(fd_vt_ - vc.head<2>()) : Eigen::Vector2f::Zero();
    const Eigen::Vector3f dv_v = geo_.r_nv.transpose() * Eigen::Vector3f(dv.x(), dv.y(), 0.0f);
    eps_dot_v = dv_v.head<2>() / h;
    if (ab_step && fd_rel_f_.allFinite()) {
      // The inverse of rel = h R_n^v (eps^v, 1) (R_n^v turns about the vertical only).
      const Eigen::Vector3f ef = geo_.r_nv.transpose() * Eigen::Vector3f(fd_rel_f_.x(), fd_rel_f_.y(), h);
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
    cont_have_ = false;
    fresh_entry_ = false;
    episode_since_ns_ = t_ns;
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
  const float ff = p_.position.eps_d_rotation_ff;
  if (ff > 0.0f) {
    // Rotating eps_d feedforward (follow_params.h): in the non-yawing frame the desired point
    // moves at psi_dot e3 x eps_d (same convention as the yaw-rate compensation above), so the
    // error rate is eps_dot_nr - psi_dot e3 x eps_d; that term is scaled by ff.
    // psi_dot: the heading law's last yaw-rate setpoint, not the measured Euler yaw rate, which
    // mixes pitch rate into yaw when rolled (q sin(phi) / cos(theta)) and, times (k1+k2) h,
    // fed the vehicle's own tilt motion back (+-11 m/s^2 limit cycle in tests/control).
    const float w = yaw_rate_ff_;
    const Eigen::Vector2f& ed = p_.position.eps_d_v;
    rate_err -= (ff * w) * Eigen::Vector2f(-ed.y(), ed.x());
    a_ff = (h * w * w) * ed;  // centripetal part: exact, not scaled
  }
  pos_.step(eps_v, rate_err, lambda, geo_.r_nv, vmeas, dt, po, a_ff);
  st_.accel_saturated = po.accel_saturated;
  st_.vel_limited = po.vel_limited;

  // Target ground velocity (heading law input): v_t = v_c + R_n^v h (eps_dot^v + psi_dot e3 x eps^v).
  const Eigen::Vector2f& rate_nr = eps_dot_v;  // LOS rate in a non-yawing frame
  Eigen::Vector3f vt = vc + geo_.r_nv * (h * Eigen::Vector3f(rate_nr.x(), rate_nr.y(), 0.0f));
  if (p_.position.rate_source == LosRateSource::kFiniteDiff && p_.position.fd_filter == FdFilter::kAlphaBeta &&
      fd_vt_ok_ && fd_vt_lp_.allFinite())
    vt.head<2>() = fd_vt_lp_;  // the heading law keeps the low-pass estimate (follow_params.h)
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
  // The lost_continue_s velocity: the position law's target velocity (observer) if it has one,
  // low-passed with lost_continue_tau_s and only if it stayed within lost_continue_tol_mps of
  // that for the last lost_continue_tau_s (follow_params.h).
  {
    const Eigen::Vector2f vcont = (p_.position.rate_source == LosRateSource::kFiniteDiff && fd_vt_ok_)
                                      ? fd_vt_
                                      : Eigen::Vector2f(ho.v_target_ned);
    const bool usable = vcont.allFinite() && vcont.norm() <= p_.position.vel_max_mps;
    const float tau = p_.lost_continue_tau_s;
    bool steady = usable;
    if (tau > 0.0f) {
      if (!usable) {
        cont_have_ = false;
      } else if (!cont_have_) {
        cont_lp_ = vcont;
        cont_have_ = true;
        cont_agree_since_ns_ = t_ns;
      } else {
        cont_lp_ += (dt / (tau + dt)) * (vcont - cont_lp_);
        if ((vcont - cont_lp_).norm() > p_.lost_continue_tol_mps) cont_agree_since_ns_ = t_ns;
      }
      steady = usable && cont_have_ && age_s(t_ns, cont_agree_since_ns_) >= tau;
    }
    continue_ok_ = steady && age_s(t_ns, episode_since_ns_) >= p_.lost_continue_after_s;
    continue_vel_ = continue_ok_ ? (tau > 0.0f ? cont_lp_ : vcont) : Eigen::Vector2f::Zero();
  }
  return sp_;
}

}  // namespace kestrel::algo
