#include "algo/control/target_velocity_observer.h"

#include <cmath>

namespace kestrel::algo {
void TargetVelocityObserver::update(const Input& in) {
  const bool same = have_ && id_ == in.id && in.t_ns > t_ && age_s(in.t_ns, t_) <= dt_max_s_;
  // A coasting track is a prediction, not a measurement: its position drifts with the
  // vehicle's own rotation (a stopped car's coasted track seems to move). Hold the estimate;
  // the observer resumes on the next measured position.
  const bool hold = in.coasting && vt_ok_ && have_ && id_ == in.id;
  ab_step_ = false;
  if (hold) {
  } else if (same) {
    const float hdt = age_s(in.t_ns, t_);
    const Eigen::Vector2f vt_raw = in.vc + (in.rel - rel_) / hdt;
    if (vt_ok_) {
      vt_lp_ += (hdt / (p_.fd_tau_s + hdt)) * (vt_raw - vt_lp_);
      if (p_.fd_filter == FdFilter::kAlphaBeta) {
        // Predict with the vehicle velocity as known input, correct by the innovation.
        const float w = p_.fd_omega_rps;
        const float ga = std::fmin(1.0f, 2.0f * p_.fd_zeta * w * hdt);
        const float gb = std::fmin(1.0f, w * w * hdt * hdt);
        const Eigen::Vector2f pred = rel_f_ + (vt_ - in.vc) * hdt;
        const Eigen::Vector2f r = in.rel - pred;
        rel_f_ = pred + ga * r;
        vt_ += (gb / hdt) * r;
        ab_step_ = true;
      } else {
        vt_ = vt_lp_;
      }
    } else {
      vt_ = vt_raw;
      vt_lp_ = vt_;
      vt_ok_ = true;
    }
  } else if (!(have_ && id_ == in.id && in.t_ns == t_)) {
    // New episode: the seed; kDifference starts from the first one-frame difference next cycle.
    vt_ok_ = false;
    if (p_.fd_seed == FdSeed::kVehicle) {
      vt_ = in.vc;
      vt_ok_ = in.vc.allFinite();
    } else if (p_.fd_seed == FdSeed::kTrack || p_.fd_seed == FdSeed::kMeasurement) {
      if (p_.fd_seed == FdSeed::kMeasurement && in.meas_ok) {
        vt_ = in.meas;
        vt_ok_ = true;
      } else if (in.track_ok) {
        vt_ = in.track;
        vt_ok_ = true;
      }
    }
    vt_lp_ = vt_;  // both estimates start from the seed
  }
  // The measurement's own velocity corrects both estimates, once per track list (the control
  // loop may run twice on one).
  if (p_.fd_meas_vel_tau_s > 0.0f && vt_ok_ && in.meas_ok && in.list_t_ns > mv_t_) {
    const float mdt = mv_t_ > 0 ? std::fmin(age_s(in.list_t_ns, mv_t_), dt_max_s_) : in.dt;
    const float k = mdt / (p_.fd_meas_vel_tau_s + mdt);
    vt_ += k * (in.meas - vt_);
    vt_lp_ += k * (in.meas - vt_lp_);
    mv_t_ = in.list_t_ns;
  }
  if (!hold) {
    if (!ab_step_) rel_f_ = in.rel;  // the alpha-beta filter starts on the measurement
    have_ = true;
    id_ = in.id;
    rel_ = in.rel;
    t_ = in.t_ns;
  }
}

}  // namespace kestrel::algo
