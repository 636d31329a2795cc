// Gains, limits and timeouts of the target-following controller (eqs. 15-19 and the height
// PID), with their documented defaults and ranges. All SI units; rates in 1/s or rad/s.
//
// kFollowParamTable (end of this file) is the one list of the YAML keys (section `control`)
// with their ranges and units; the struct initialisers are the defaults.
//
// Range of k1, k2 (eq. 15). Theorem 2 needs only k1 > 0, k2 > 0: with eps_ddot^v = -lambda a^v
// the error e = eps^v - eps_d obeys e'' + (k1+k2) e' + k1 k2 e = 0, poles -k1, -k2. The table
// accepts the range the closed-loop test verifies (point mass with a 0.1 s acceleration lag and
// tilt, 30 Hz, saturations on), 0.8 .. 3.0 1/s: at 0.8 it settles to 1 % of |eps_d| + 0.01
// within 10 s from |e| <= 0.6; 3.0 stays well below the autopilot's acceleration bandwidth
// (~10 rad/s) and the Nyquist rate of a 30 Hz loop, and keeps the eps_dot noise gain
// (k1+k2)/lambda bounded.
#pragma once
#include <cstdint>

#include <Eigen/Core>

#include "algo/control/virtual_frame.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo {

// Seconds from `then` to `now` (nanosecond stamps), as the controller and its stages count them.
inline float age_s(std::int64_t now, std::int64_t then) { return 1e-9f * static_cast<float>(now - then); }

enum class OutputMode : std::uint8_t { kAccel = 0, kVelocity };  // follow-mode setpoint kind

// Where the kFiniteDiff target-velocity observer starts (PositionParams::fd_seed).
enum class FdSeed : std::uint8_t { kDifference, kTrack, kVehicle, kMeasurement };
// The kFiniteDiff target-velocity observer's filter (PositionParams::fd_filter).
enum class FdFilter : std::uint8_t { kLowPass, kAlphaBeta };
// How eps_dot^c enters eq. (14).
enum class LosRateSource : std::uint8_t {
  kTrack = 0,      // TrackReport::vel, the tracker's estimate of d eps^c / dt (paper)
  kFiniteDiff,     // target-velocity observer: finite difference of the NED relative position
                   // h R_n^v eps^v of the same track id plus the vehicle velocity, low-passed;
                   // eps_dot^v = lambda R_v^n (v_t - v_c) (ignores TrackReport::vel)
};

struct PositionParams {
  float k1 = 1.5f;  // 1/s, eq. (15)
  float k2 = 1.5f;  // 1/s, eq. (15)
  // Desired virtual line of sight eps_d^v (x, y). Default (0, -1): the target at the image
  // centre for the default 45-deg mount in level flight, i.e. one height ahead of the vehicle
  // (virtual y points backwards for a forward-looking camera; see eps_d_for_image_point()).
  Eigen::Vector2f eps_d_v{0.0f, -1.0f};
  float accel_max_mps2 = 3.0f;  // horizontal |a| limit
  float vel_max_mps = 8.0f;     // horizontal |v| limit (setpoint, and braking in accel mode)
  float vel_limit_gain = 2.0f;  // 1/s: braking accel per m/s of over-speed in accel mode
  // Saturation in cascade form (see position_controller.h): the closing-speed demand
  // h * k1 k2/(k1+k2) |eps - eps_d| is limited to this, so a saturated loop does not overshoot.
  float closing_speed_max_mps = 3.0f;
  // Velocity output: v_sp = v + tau * a, so that an autopilot whose horizontal velocity loop
  // has time constant tau (PX4: 1/MPC_XY_VEL_P_ACC ~ 0.55 s) produces the acceleration a.
  float autopilot_vel_tau_s = 0.5f;
  float height_min_m = 1.0f;    // below this height the position law holds (lambda = 1/h)
  float eps_v_max = 4.0f;       // |eps^v| above this (target near the horizon): hold
  float min_depth = 0.05f;      // smallest accepted e3' R_c^v eps^c in eq. (13)
  // kFiniteDiff: a coasting track's position is a prediction (it drifts with the vehicle's own
  // rotation): the observer holds its estimate while the followed track coasts and resumes on
  // the next measured position.
  LosRateSource rate_source = LosRateSource::kFiniteDiff;
  float fd_tau_s = 0.5f;        // kFiniteDiff, kLowPass: low-pass time constant of the target velocity
  // kFiniteDiff: the observer's filter. kLowPass: a first-order low-pass (fd_tau_s) of the
  // one-frame difference, which carries the per-frame centroid noise times the frame rate and
  // passes it to the setpoint through (k1+k2). kAlphaBeta: a second-order (alpha-beta,
  // steady-state constant-velocity Kalman) filter of the relative position with the vehicle
  // velocity as known input: predict rel += (v_t - v_c) dt, correct rel by 2 zeta w dt and v_t
  // by w^2 dt of the innovation, w = fd_omega_rps, zeta = fd_zeta. Its velocity estimate rolls
  // off the position noise as 1/f; a target accelerating at a is followed with a velocity lag of
  // 2 zeta a / w. The heading law is given the low-pass estimate (fd_tau_s), updated beside it:
  // the yaw error was smaller with it in the closed-loop suite.
  // kAlphaBeta: eqs. (15)-(19) use the filtered relative position (as eps^v) instead of the
  // measured one; the k1 k2 term then no longer passes the centroid noise straight to the
  // setpoint. The filter follows a constant relative velocity without lag.
  FdFilter fd_filter = FdFilter::kAlphaBeta;
  float fd_omega_rps = 3.0f;
  float fd_zeta = 0.7f;
  // kFiniteDiff: where the observer starts when following starts (engage, re-acquisition, new
  // track). kDifference: the first one-frame difference of the relative position (its noise is
  // the centroid noise times the frame rate: a phantom target velocity at engage). kTrack: the
  // tracker's velocity (ground-relative: the tracker transfers by the homography) mapped to the
  // ground at the measured height. kVehicle: zero relative velocity. kMeasurement: the velocity
  // the track's measurement of that scan measured itself (TrackReport::meas_vel, see
  // fd_meas_vel_tau_s), mapped like kTrack; kTrack when there is none. A track born from a car
  // that starts from rest has a velocity fitted to a few frames of a centroid that moves with its
  // membership, which can point backwards.
  FdSeed fd_seed = FdSeed::kMeasurement;
  float fd_seed_max_mps = 15.0f;  // a larger seed (a bad track velocity) is not used
  // kFiniteDiff: the target's velocity as its measurement measured it (TrackReport::meas_vel:
  // the mean homography-compensated flow of the cluster's features, ground-relative), mapped to
  // the ground at the measured height like the kTrack seed, corrects the observer's velocity
  // (both the filter's and the heading law's low-pass) by dt / (fd_meas_vel_tau_s + dt) of the
  // difference, on every frame with such a measurement: the centroid is differentiated with its
  // membership noise, the mean flow of the cluster's features averages per-feature
  // displacements. 0: off. Values above fd_seed_max_mps are ignored.
  float fd_meas_vel_tau_s = 0.1f;
  // Theorem 2 assumes a non-rotating virtual frame, but it turns with the vehicle's yaw; eq. (14)
  // then contains the apparent LOS motion -psi_dot e3 x eps^v. eq. (15) is given
  // eps_dot^v + psi_dot e3 x eps^v (the rate in a non-yawing frame; kFiniteDiff's is one by
  // construction): the yaw-induced offset is corrected through the k1 k2 term instead of being
  // chased as a (large, 1/lambda-amplified) rate.
  // Beyond the paper: eps_d^v is fixed in the virtual frame, which turns with the vehicle, so
  // while the heading law yaws the vehicle the desired relative position circles the target.
  // With the non-yawing LOS rate eq. (15) sees the desired point's motion as an error and lags
  // it: the target drifts off the centre at every turn.
  // Feedforward of the rotating eps_d: the error rate is eps_dot - f psi_dot e3 x eps_d, and
  // the desired point's centripetal acceleration a_ff^v = h psi_dot^2 eps_d is added (not
  // scaled; psi_ddot neglected), f = eps_d_rotation_ff in [0, 1], 0 disables both. f = 1 is the
  // exact kinematic feedforward, but it asks h psi_dot of relative speed the moment the yaw
  // starts and saturates accel_max; a partial one keeps the loop out of saturation. psi_dot is
  // the heading law's last yaw-rate setpoint (see follow_controller.cpp).
  float eps_d_rotation_ff = 0.85f;
};

struct HeadingParams {
  float speed_on_mps = 0.7f;     // follow the target's course above this ground speed
  float speed_off_mps = 0.5f;    // ... and hold the last desired yaw below this (hysteresis)
  float k_yaw = 0.8f;            // 1/s, yaw-rate command per rad of yaw error
  float yaw_rate_max_rps = 0.3f; // |yaw rate| limit (also the slew rate of the yaw setpoint)
  float vel_tau_s = 0.3f;        // low-pass time constant of the target ground-velocity estimate
  // While the followed target is coasting (FollowParams::coast_s), hold the heading (yaw rate
  // 0) instead of steering on a course estimate the last, thinning measurements may have bent.
  bool hold_coasting = true;
};

struct PidGains {
  float kp = 0, ki = 0, kd = 0;  // kd acts on the measured height rate (derivative on measurement)
  float i_max = 0;               // |integral term| limit (output units)
  float out_max = 0;             // |output| limit
};

struct HeightParams {
  float height_sp_m = 10.0f;  // desired height above ground
  // Accel output (m/s^2 up per m of error; kd per m/s): wn = 1 rad/s, zeta = 0.75.
  PidGains accel{1.0f, 0.1f, 1.5f, 1.0f, 2.0f};
  // Velocity output (m/s up per m of error); no derivative term.
  PidGains vel{0.8f, 0.05f, 0.0f, 0.5f, 1.5f};
  float range_min_m = 0.2f;     // rangefinder readings outside [min, max] are invalid
  float range_max_m = 40.0f;
  float gate_m = 1.5f;          // outlier gate |h - h_pred| > gate_m + gate_rate_mps * dt
  float gate_rate_mps = 4.0f;
  int max_rejects = 5;          // after this many consecutive outliers accept (terrain step)
  float deriv_tau_s = 0.1f;     // low-pass of the measured height rate
  // true: HeightSample is the slant range along body z (PX4/ArduPilot DISTANCE_SENSOR and the
  // TFmini report it raw), multiplied by cos(roll) cos(pitch); off, the height hold flies low
  // and follows the pitch oscillation.
  bool tilt_compensate = true;
};

struct FollowParams {
  PositionParams position;
  HeadingParams heading;
  HeightParams height;
  Eigen::Matrix3f mount_r_cb = camera_mount_pitched_down(0.78539816f);  // body -> camera
  OutputMode output = OutputMode::kAccel;  // the heading goes out as a yaw rate
  float acquire_timeout_s = 10.0f;   // acquire -> hold
  float lost_timeout_s = 6.0f;       // lost -> hold
  // Beyond the paper: for the first lost_continue_s of `lost` caused by the target alone (no
  // selected target, or a coast past coast_s; never an attitude, height or stale-input fault)
  // the vehicle keeps flying at the target's last estimated ground velocity (velocity setpoint,
  // yaw rate 0, no climb) instead of stopping, so that a target hidden for a few seconds
  // (under trees) comes out of cover where the camera looks. 0: hold at once. Only after a
  // follow episode of at least lost_continue_after_s on the same target (an established track,
  // not a false one followed for a moment).
  float lost_continue_s = 3.0f;
  float lost_continue_after_s = 4.0f;
  // The velocity decays as exp(-t/decay) over those seconds (0: constant): a stopped target is
  // lost the same way as a hidden one (not "moving"), and a constant velocity overruns it.
  float lost_continue_decay_s = 6.0f;
  // The velocity flown is the estimate low-passed with lost_continue_tau_s, and only if the
  // estimate stayed within lost_continue_tol_mps of it for the last lost_continue_tau_s; else
  // the hold: a stopping car thins out to a few features while the vehicle brakes hard, and its
  // estimate can jump sideways. 0: the last estimate, unchecked.
  float lost_continue_tau_s = 1.0f;
  float lost_continue_tol_mps = 1.5f;
  // Ride-through of brief detection gaps: while following, a selected target that is coasting
  // (TrackReport::good false: the tracker predicts it without measurements, the selector keeps
  // its ID) is followed with the normal law on its predicted eps and rate for as long as its
  // last measurement is at most coast_s old (since_update_s + age of the track list); after
  // that: lost (hold, then lost_timeout_s). Acquisition and re-acquisition need a good track.
  // 0: a coasting target is lost at once. Every other failsafe (attitude, height, stale track
  // list, horizon) still holds in the same cycle.
  float coast_s = 0.7f;
  float attitude_max_age_s = 0.1f;   // older attitude: hold
  float height_max_age_s = 0.3f;     // no accepted rangefinder reading for this long: hold
  float target_max_age_s = 0.25f;    // track list older than this: hold
  float velocity_max_age_s = 0.2f;   // optional vehicle velocity older than this is ignored
  float future_tolerance_s = 0.05f;  // inputs stamped later than t + this are rejected
  float dt_max_s = 0.2f;             // longer control gaps reset filters/integrators
};

// eps_d^v that puts the target at the normalized image point eps_c in level flight.
Eigen::Vector2f eps_d_for_image_point(const Eigen::Matrix3f& mount_r_cb, const Eigen::Vector2f& eps_c);


// The YAML keys of section `control` (see the top of this file; app/core/app_config.cpp reads
// them, `kestrel --print-config` writes them).
inline constexpr const char* kOutputModeNames[] = {"acceleration", "velocity", nullptr};
inline constexpr const char* kLosRateNames[] = {"track", "finite_diff", nullptr};
inline constexpr const char* kFdFilterNames[] = {"lowpass", "alpha_beta", nullptr};
inline constexpr const char* kFdSeedNames[] = {"difference", "track", "vehicle", "measurement", nullptr};

inline constexpr rt::ParamDef kFollowParamTable[] = {
    rt::choice<FollowParams>("output", [](FollowParams& p) -> auto& { return p.output; }, kOutputModeNames,
        "setpoint kind: acceleration (SET_POSITION_TARGET_LOCAL_NED type_mask 3135) | velocity (1479)"),
    rt::choice<FollowParams>("los_rate", [](FollowParams& p) -> auto& { return p.position.rate_source; }, kLosRateNames,
        "line-of-sight rate in eq. (14): track (the tracker's velocity, as the paper) | finite_diff (the target-velocity observer on the relative position)"),
    rt::param<FollowParams>("k1", [](FollowParams& p) -> auto& { return p.position.k1; }, 0.8, 3.0, "1/s",
        "eq. (15) gain (the range the closed-loop test verifies)"),
    rt::param<FollowParams>("k2", [](FollowParams& p) -> auto& { return p.position.k2; }, 0.8, 3.0, "1/s",
        "eq. (15) gain"),
    rt::param<FollowParams>("eps_d", [](FollowParams& p) -> auto& { return p.position.eps_d_v; }, -5, 5, "",
        "desired line of sight [x, y] in the virtual image plane ([0, -1]: the target one height ahead)"),
    rt::param<FollowParams>("accel_max_mps2", [](FollowParams& p) -> auto& { return p.position.accel_max_mps2; }, 0.1, 20, "m/s^2",
        "horizontal acceleration limit"),
    rt::param<FollowParams>("vel_max_mps", [](FollowParams& p) -> auto& { return p.position.vel_max_mps; }, 0.1, 30, "m/s",
        "horizontal velocity limit"),
    rt::param<FollowParams>("closing_speed_max_mps", [](FollowParams& p) -> auto& { return p.position.closing_speed_max_mps; }, 0.1, 30, "m/s",
        "limit of the closing-speed demand h k1 k2/(k1+k2) |eps - eps_d| (no overshoot when saturated)"),
    rt::param<FollowParams>("eps_d_rotation_ff", [](FollowParams& p) -> auto& { return p.position.eps_d_rotation_ff; }, 0, 1, "",
        "feedforward of the desired line of sight turning with the vehicle's yaw (0: eq. (15) as printed, 1: exact)"),
    rt::param<FollowParams>("fd_tau_s", [](FollowParams& p) -> auto& { return p.position.fd_tau_s; }, 0.01, 5, "s",
        "finite_diff: low-pass time constant of the target-velocity estimate the heading law uses (and the lowpass observer)"),
    rt::choice<FollowParams>("fd_seed", [](FollowParams& p) -> auto& { return p.position.fd_seed; }, kFdSeedNames,
        "finite_diff: the observer's start: difference (first one-frame difference) | track (the tracker's velocity) | vehicle (zero relative velocity) | measurement (the measurement's own flow velocity, else track)"),
    rt::choice<FollowParams>("fd_filter", [](FollowParams& p) -> auto& { return p.position.fd_filter; }, kFdFilterNames,
        "finite_diff: the observer: lowpass (first-order low-pass of the one-frame difference) | alpha_beta (second-order filter of the relative position)"),
    rt::param<FollowParams>("fd_omega_rps", [](FollowParams& p) -> auto& { return p.position.fd_omega_rps; }, 0.1, 20, "rad/s",
        "alpha_beta: natural frequency (a target accelerating at a lags by 2 zeta a / omega)"),
    rt::param<FollowParams>("fd_zeta", [](FollowParams& p) -> auto& { return p.position.fd_zeta; }, 0.1, 3, "",
        "alpha_beta: damping"),
    rt::param<FollowParams>("fd_meas_vel_tau_s", [](FollowParams& p) -> auto& { return p.position.fd_meas_vel_tau_s; }, 0, 10, "s",
        "finite_diff: the measurement's own velocity (its features' mean compensated flow) corrects the observer by dt / (tau + dt) per frame; 0: off"),
    rt::param<FollowParams>("height_min_m", [](FollowParams& p) -> auto& { return p.position.height_min_m; }, 0.1, 100, "m",
        "below this height the position law holds"),
    rt::param<FollowParams>("height_sp_m", [](FollowParams& p) -> auto& { return p.height.height_sp_m; }, 0.5, 120, "m",
        "height hold above ground (rangefinder)"),
    rt::param<FollowParams>("range_max_m", [](FollowParams& p) -> auto& { return p.height.range_max_m; }, 1, 500, "m",
        "rangefinder readings beyond this are invalid"),
    rt::param<FollowParams>("range_tilt_compensate", [](FollowParams& p) -> auto& { return p.height.tilt_compensate; },
        "the rangefinder reports the slant range along body z (DISTANCE_SENSOR, TFmini): multiply by cos(roll) cos(pitch)"),
    rt::param<FollowParams>("yaw_rate_max_rps", [](FollowParams& p) -> auto& { return p.heading.yaw_rate_max_rps; }, 0.05, 6, "rad/s",
        "yaw-rate limit (also the slew rate of the yaw setpoint)"),
    rt::param<FollowParams>("k_yaw", [](FollowParams& p) -> auto& { return p.heading.k_yaw; }, 0.05, 20, "1/s",
        "yaw-rate command per rad of heading error (eqs. 16-19)"),
    rt::param<FollowParams>("yaw_hold_coasting", [](FollowParams& p) -> auto& { return p.heading.hold_coasting; },
        "hold the heading (yaw rate 0) while the followed target coasts"),
    rt::param<FollowParams>("heading_speed_on_mps", [](FollowParams& p) -> auto& { return p.heading.speed_on_mps; }, 0, 20, "m/s",
        "align the heading with the target's course above this ground speed"),
    rt::param<FollowParams>("heading_speed_off_mps", [](FollowParams& p) -> auto& { return p.heading.speed_off_mps; }, 0, 20, "m/s",
        "... and hold the last desired yaw below this (hysteresis)"),
    rt::param<FollowParams>("acquire_timeout_s", [](FollowParams& p) -> auto& { return p.acquire_timeout_s; }, 0.1, 3600, "s",
        "acquire without a target this long: hold"),
    rt::param<FollowParams>("lost_timeout_s", [](FollowParams& p) -> auto& { return p.lost_timeout_s; }, 0.1, 3600, "s",
        "lost this long: hold"),
    rt::param<FollowParams>("coast_s", [](FollowParams& p) -> auto& { return p.coast_s; }, 0, 5, "s",
        "keep following a coasting (predicted, unmeasured) target this long before lost"),
    rt::param<FollowParams>("lost_continue_s", [](FollowParams& p) -> auto& { return p.lost_continue_s; }, 0, 30, "s",
        "after a target loss (target faults only) fly on at its last ground velocity this long, then hold; 0: hold at once"),
    rt::param<FollowParams>("lost_continue_after_s", [](FollowParams& p) -> auto& { return p.lost_continue_after_s; }, 0, 60, "s",
        "... only after following the same target this long"),
    rt::param<FollowParams>("lost_continue_decay_s", [](FollowParams& p) -> auto& { return p.lost_continue_decay_s; }, 0, 60, "s",
        "... the velocity decaying as exp(-t / decay); 0: constant"),
    rt::param<FollowParams>("lost_continue_tau_s", [](FollowParams& p) -> auto& { return p.lost_continue_tau_s; }, 0, 10, "s",
        "... the velocity low-passed with this time constant, flown only if the estimate stayed within lost_continue_tol_mps of it that long"),
    rt::param<FollowParams>("lost_continue_tol_mps", [](FollowParams& p) -> auto& { return p.lost_continue_tol_mps; }, 0.01, 20, "m/s",
        "... that tolerance"),
    rt::param<FollowParams>("attitude_max_age_s", [](FollowParams& p) -> auto& { return p.attitude_max_age_s; }, 0.01, 5, "s",
        "older attitude: hold"),
    rt::param<FollowParams>("height_max_age_s", [](FollowParams& p) -> auto& { return p.height_max_age_s; }, 0.01, 5, "s",
        "no accepted rangefinder reading this long: hold"),
    rt::param<FollowParams>("target_max_age_s", [](FollowParams& p) -> auto& { return p.target_max_age_s; }, 0.01, 5, "s",
        "older track list: hold"),
};

}  // namespace kestrel::algo
