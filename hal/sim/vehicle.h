// Multirotor rigid-body model for kestrel-sim (hal/sim), NED world, FRD body. Translational:
// m a = m g e3 - T R_nb e3 - c_lin (v - w) - c_quad |v - w| (v - w), with wind w = mean + gusts
// (first-order Gauss-Markov per axis, seeded). Rotational: an ideal attitude loop of the
// flight controller: the attitude error (quaternion) gives a rate command (P gain, rate
// limits; tilt-prioritized, the yaw part weighted as PX4's MC_YAW_WEIGHT), the body rates follow it with a first-order time constant, the quaternion is
// integrated exactly per step. Thrust follows its command with a first-order time constant and
// is limited to [min, max] * m g; the commanded tilt is limited. The input is a desired
// acceleration (NED) and a yaw (or yaw-rate) command; VehicleModel turns it into a thrust
// vector and attitude (PX4's "acceleration -> thrust + attitude" mapping). Fixed-step
// semi-implicit Euler (dt ~ 1 ms), allocation-free, deterministic.
#pragma once
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hal/sim/sim_rng.h"

namespace kestrel::hal::sim {

constexpr double kGravity = 9.80665;

struct VehicleParams {
  double mass_kg = 1.5;
  double thrust_min_g = 0.1;     // thrust limits as multiples of m g
  double thrust_max_g = 2.2;
  double tau_thrust_s = 0.04;
  double tau_rate_s = 0.03;      // body rate response
  double att_gain = 7.0;         // rad/s per rad of attitude error
  double yaw_weight = 0.4;       // yaw share of the attitude error (tilt first, as PX4's MC_YAW_WEIGHT)
  double max_rate_rad_s = 3.0;   // roll/pitch rate limit
  double max_yaw_rate_rad_s = 1.5;
  double max_tilt_rad = 0.6;
  double drag_lin = 0.15;        // N per m/s
  double drag_quad = 0.05;       // N per (m/s)^2
  // Wind: mean (NED, m/s) plus gusts with this standard deviation and correlation time.
  Eigen::Vector3d wind_mean = Eigen::Vector3d::Zero();
  double gust_sigma_m_s = 0;
  double gust_tau_s = 2.0;
};

struct VehicleState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // NED position of the body origin
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // last acceleration (NED)
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  // FRD rates
  Eigen::Vector3d specific_force_b = Eigen::Vector3d(0, 0, -kGravity);  // what an accelerometer feels
  double thrust_n = 0;
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();
};

// Attitude command of the FCU: desired acceleration, heading mode.
struct AccelCommand {
  Eigen::Vector3d accel_ned = Eigen::Vector3d::Zero();
  bool use_yaw_rate = true;      // true: hold yaw + rate / gain (bare rate); false: track yaw_rad
  double yaw_rad = 0;
  double yaw_rate_rad_s = 0;     // rate (use_yaw_rate) or feed-forward rate with yaw_rad
};

class VehicleModel {
 public:
  void init(const VehicleParams& p, const VehicleState& s0, std::uint64_t seed);
  void step(const AccelCommand& cmd, double dt_s);
  const VehicleState& state() const { return s_; }
  const VehicleParams& params() const { return p_; }
  double yaw_rad() const;
  void set_wind(const Eigen::Vector3d& mean, double gust_sigma) {
    p_.wind_mean = mean;
    p_.gust_sigma_m_s = gust_sigma;
  }

 private:
  VehicleParams p_;
  VehicleState s_;
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  SimRng rng_;
};

double yaw_of(const Eigen::Quaterniond& q_nb);
double wrap_pi(double a);

}  // namespace kestrel::hal::sim
