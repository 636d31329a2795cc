// The controller's output to the FCU layer, free of MAVLink types. The MAVLink layer maps it
// onto SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED):
//   kAccel    accel_ned (+ yaw_rate or yaw if valid): type_mask 3135 (accel only) drops the yaw
//             fields; 1087 = accel + yaw rate, 2111 = accel + yaw keep them.
//   kVelocity vel_ned + yaw rate: type_mask 1479 (vel + yaw rate); 2503 = vel + yaw.
//   kHold     brake and hold: accel_ned = 0 AND vel_ned = 0 AND yaw_rate = 0, all marked valid,
//             so either encoding (zero velocity + zero yaw rate, type_mask 1479, preferred; or
//             zero acceleration, 3135) is safe. Zero velocity holds position; zero acceleration
//             alone only keeps the current velocity, so the FCU layer should prefer 1479.
// Sign conventions: NED world; accel_ned/vel_ned are the vehicle's (not the target's); z is
// positive DOWN (a climb is a negative z); yaw is the NED heading (0 = north, +pi/2 = east,
// clockwise seen from above), yaw rate positive clockwise seen from above.
// Every field is finite in every setpoint the controller emits (tests/control assert it).
#pragma once
#include <cstdint>

#include <Eigen/Core>

namespace kestrel::algo {

enum class SetpointMode : std::uint8_t { kHold = 0, kAccel, kVelocity };

enum class FollowState : std::uint8_t {
  kIdle = 0,  // not engaged
  kAcquire,   // engaged, waiting for a valid selected target
  kFollow,    // following: eqs. 15-19 + height PID
  kLost,      // target (or an input) lost: brake and hold, waiting for re-acquisition
  kHold,      // acquisition or loss timed out: hold until engage() or disengage()
};

// Why the setpoint is what it is (the first failing check when it is a hold).
enum class SetpointReason : std::uint8_t {
  kFollowing = 0,
  kIdle,
  kNotInitialized,
  kAcquiring,         // no target yet
  kTargetLost,        // no selected target this cycle
  kTargetInvalid,     // non-finite target position/velocity
  kTargetStale,       // track list older than target_max_age_s (or from the future)
  kTargetBelowHorizon,// line of sight not below the camera's horizontal plane, or |eps^v| huge
  kAttitudeInvalid,   // flag false, non-finite or non-unit quaternion, future timestamp
  kAttitudeStale,     // attitude older than attitude_max_age_s
  kHeightInvalid,     // no accepted rangefinder reading yet
  kHeightStale,       // last accepted rangefinder reading older than height_max_age_s
  kHeightTooLow,      // height below position.height_min_m (lambda = 1/h would blow up)
  kTimeInvalid,       // t_ns went backwards
  kAcquireTimeout,    // acquire lasted longer than acquire_timeout_s
  kLostTimeout,       // lost lasted longer than lost_timeout_s
  kNonFiniteOutput,   // internal guard: a computed command was not finite
};

const char* to_string(SetpointReason r);
const char* to_string(FollowState s);

struct Setpoint {
  SetpointMode mode = SetpointMode::kHold;
  SetpointReason reason = SetpointReason::kNotInitialized;
  FollowState state = FollowState::kIdle;
  Eigen::Vector3f accel_ned = Eigen::Vector3f::Zero();  // m/s^2
  Eigen::Vector3f vel_ned = Eigen::Vector3f::Zero();    // m/s
  float yaw_rad = 0;                                    // NED heading, (-pi, pi]
  float yaw_rate_rps = 0;                               // rad/s
  bool accel_valid = false;
  bool vel_valid = false;
  bool yaw_valid = false;
  bool yaw_rate_valid = false;
  std::uint32_t target_id = 0;  // track followed (0: none)
  std::int64_t t_ns = 0;
};

}  // namespace kestrel::algo
