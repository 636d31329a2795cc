// Fly-on after a target loss (beyond the paper; FollowParams::lost_continue_*): for the first
// lost_continue_s of a loss caused by the target alone, the vehicle keeps flying at the target's
// last estimated ground velocity instead of stopping, so that a target hidden for a few seconds
// comes out of cover where the camera looks. One stage of the follow controller: while
// following it watches the velocity estimate (observe), in `lost` it says whether and how fast
// to fly on (velocity). The estimate is low-passed with lost_continue_tau_s and used only if it
// stayed within lost_continue_tol_mps of that for lost_continue_tau_s, and only after following
// the same target for lost_continue_after_s; the velocity flown decays as
// exp(-t / lost_continue_decay_s). No allocation; time comes in as an argument.
#pragma once
#include <cstdint>

#include <Eigen/Core>

#include "algo/control/follow_params.h"

namespace kestrel::algo {

class LostContinue {
 public:
  void set_params(const FollowParams& p) { p_ = p; }
  // A new follow episode (engage, another target, a long gap) starts at t_ns.
  void restart(std::int64_t t_ns) {
    have_lp_ = false;
    episode_since_ns_ = t_ns;
  }
  // One follow cycle: v the target's ground velocity estimate (NE, m/s), dt the cycle's step.
  void observe(const Eigen::Vector2f& v, float dt, std::int64_t t_ns);
  // In `lost` for t_lost seconds of a target fault: true and the velocity to fly while it may.
  bool velocity(float t_lost, Eigen::Vector2f& v_ne) const;

 private:
  FollowParams p_{};
  Eigen::Vector2f vel_ = Eigen::Vector2f::Zero();  // what a loss now would fly
  bool ok_ = false;
  Eigen::Vector2f lp_ = Eigen::Vector2f::Zero();   // the estimate, low-passed
  bool have_lp_ = false;
  std::int64_t agree_since_ns_ = 0;                // the estimate within tolerance of lp_ since
  std::int64_t episode_since_ns_ = 0;
};

}  // namespace kestrel::algo
