// Target-velocity observer (beyond the paper; LosRateSource::kFiniteDiff): the target's ground
// velocity from the NED relative position of the followed track, h R_n^v (eps^v, 1), with the
// vehicle velocity as known input. One stage of the follow controller: it takes this cycle's
// relative position and the velocities the track offers, and returns the estimates; eq. (14)'s
// line-of-sight rate is then eps_dot^v = R_v^n (v_t - v_c) / h, yaw-free by construction.
//   kLowPass:   first-order low-pass (fd_tau_s) of the one-frame difference.
//   kAlphaBeta: steady-state constant-velocity Kalman (alpha-beta) filter of the relative
//               position, natural frequency fd_omega_rps, damping fd_zeta; its filtered
//               position replaces the measured one in eqs. (15)-(19).
// The heading law gets the low-pass estimate in both modes. A new episode (another track, or a
// gap longer than dt_max_s) starts from the seed (PositionParams::fd_seed); a coasting track is
// a prediction and leaves the estimate alone; the measurement's own velocity (the features'
// mean compensated flow, once per track list) corrects both estimates by dt / (tau + dt).
// No allocation; time comes in as an argument.
#pragma once
#include <cstdint>

#include <Eigen/Core>

#include "algo/control/follow_params.h"

namespace kestrel::algo {

class TargetVelocityObserver {
 public:
  struct Input {
    std::uint32_t id = 0;               // the followed track
    std::int64_t t_ns = 0;              // this cycle
    std::int64_t list_t_ns = 0;         // the track list the track comes from
    float dt = 0;                       // this cycle's control step (0 after a gap)
    Eigen::Vector2f rel = Eigen::Vector2f::Zero();  // NED relative position target - vehicle, m
    Eigen::Vector2f vc = Eigen::Vector2f::Zero();   // vehicle NE velocity, m/s
    bool coasting = false;              // the track is predicted, not measured, this cycle
    // Ground velocities (NE, m/s) the track offers, each with its validity: its measurement's
    // own (TrackReport::meas_vel) and the tracker's (TrackReport::vel).
    bool meas_ok = false;
    Eigen::Vector2f meas = Eigen::Vector2f::Zero();
    bool track_ok = false;
    Eigen::Vector2f track = Eigen::Vector2f::Zero();
  };

  void set_params(const PositionParams& p, float dt_max_s) {
    p_ = p;
    dt_max_s_ = dt_max_s;
  }
  void reset() {
    have_ = false;
    mv_t_ = 0;
  }
  void update(const Input& in);

  bool velocity_ok() const { return vt_ok_; }
  const Eigen::Vector2f& velocity() const { return vt_; }        // the position law's estimate
  const Eigen::Vector2f& velocity_lp() const { return vt_lp_; }  // the heading law's (low-pass)
  // kAlphaBeta stepped this cycle: the filtered relative position replaces the measured one.
  bool filtered_position_ok() const { return ab_step_ && rel_f_.allFinite(); }
  const Eigen::Vector2f& filtered_position() const { return rel_f_; }

 private:
  PositionParams p_{};
  float dt_max_s_ = 0.2f;
  std::uint32_t id_ = 0;
  Eigen::Vector2f rel_ = Eigen::Vector2f::Zero();    // last measured relative position
  Eigen::Vector2f vt_ = Eigen::Vector2f::Zero();     // filtered target velocity
  Eigen::Vector2f rel_f_ = Eigen::Vector2f::Zero();  // kAlphaBeta: filtered relative position
  Eigen::Vector2f vt_lp_ = Eigen::Vector2f::Zero();  // the low-pass estimate
  std::int64_t t_ = 0;
  bool have_ = false;
  std::int64_t mv_t_ = 0;  // the track list whose measurement velocity was last applied
  bool vt_ok_ = false;
  bool ab_step_ = false;
};

}  // namespace kestrel::algo
