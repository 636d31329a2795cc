#include "algo/control/lost_continue.h"

#include <cmath>

namespace kestrel::algo {
void LostContinue::observe(const Eigen::Vector2f& v, float dt, std::int64_t t_ns) {
  const bool usable = v.allFinite() && v.norm() <= p_.position.vel_max_mps;
  const float tau = p_.lost_continue_tau_s;
  bool steady = usable;
  if (tau > 0.0f) {
    if (!usable) {
      have_lp_ = false;
    } else if (!have_lp_) {
      lp_ = v;
      have_lp_ = true;
      agree_since_ns_ = t_ns;
    } else {
      lp_ += (dt / (tau + dt)) * (v - lp_);
      if ((v - lp_).norm() > p_.lost_continue_tol_mps) agree_since_ns_ = t_ns;
    }
    steady = usable && have_lp_ && age_s(t_ns, agree_since_ns_) >= tau;
  }
  ok_ = steady && age_s(t_ns, episode_since_ns_) >= p_.lost_continue_after_s;
  vel_ = ok_ ? (tau > 0.0f ? lp_ : v) : Eigen::Vector2f::Zero();
}

bool LostContinue::velocity(float t_lost, Eigen::Vector2f& v_ne) const {
  if (!ok_ || !(p_.lost_continue_s > 0.0f) || !(t_lost <= p_.lost_continue_s)) return false;
  const float k = p_.lost_continue_decay_s > 0.0f ? std::exp(-t_lost / p_.lost_continue_decay_s) : 1.0f;
  v_ne = k * vel_;
  return true;
}

}  // namespace kestrel::algo
