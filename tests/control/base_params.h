// Follow-controller parameters shared by the tests in tests/control.
#pragma once
#include "algo/control/follow_params.h"

namespace kestrel::test {

// The parameters the mechanism tests were written against: the paper's law (eqs. 13-19,
// LOS rate from the tracker, heading gain 2.5 1/s, 1 rad/s) with the rotating-eps_d feedforward
// at 0.5 and no ride-through. Each test switches on the mechanism it tests. The shipped
// defaults (FollowParams{}) are flown closed loop by tests/sim.
inline algo::FollowParams base_params() {
  algo::FollowParams p;
  p.position.rate_source = algo::LosRateSource::kTrack;
  p.position.fd_tau_s = 0.3f;
  p.position.fd_filter = algo::FdFilter::kLowPass;
  p.position.fd_omega_rps = 2.0f;
  p.position.fd_seed = algo::FdSeed::kTrack;
  p.position.fd_meas_vel_tau_s = 0.0f;
  p.position.eps_d_rotation_ff = 0.5f;
  p.heading.k_yaw = 2.5f;
  p.heading.yaw_rate_max_rps = 1.0f;
  p.heading.hold_coasting = false;
  p.lost_timeout_s = 3.0f;
  p.lost_continue_s = 0.0f;
  p.lost_continue_after_s = 2.0f;
  p.lost_continue_decay_s = 0.0f;
  return p;
}

}  // namespace kestrel::algo::test
