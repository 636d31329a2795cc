// Simulated flight controller for kestrel-sim (hal/sim), behaving like PX4 in OFFBOARD: it
// speaks MAVLink v2 through Kestrel's own codec (hal/mavlink) over the simulated UART
// (any hal::FcuLink), streams HEARTBEAT (1 Hz), ATTITUDE_QUATERNION, HIGHRES_IMU,
// LOCAL_POSITION_NED and DISTANCE_SENSOR at rates changeable by MAV_CMD_SET_MESSAGE_INTERVAL,
// acks COMMAND_LONG (SET_MESSAGE_INTERVAL, DO_SET_MODE, ARM_DISARM) and accepts
// SET_POSITION_TARGET_LOCAL_NED: acceleration (type_mask 3135), velocity + yaw rate (1479), and
// generally any pos/vel/accel/yaw/yaw-rate combination its type_mask selects, in LOCAL_NED or
// BODY_NED. Without a setpoint for setpoint_timeout_s (1 s) it falls back to position hold
// (hover where it is), like PX4's offboard-loss failsafe; with auto_offboard it enters OFFBOARD
// as soon as setpoints stream (the pilot's mode switch), otherwise only on DO_SET_MODE.
// Telemetry passes through the sensor models (noise, bias, dropouts, outliers) and the fault
// switches (heartbeat loss, stale attitude/IMU). Capacity: kTxBuf bytes per step. No heap.
#pragma once
#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hal/interfaces/fcu_link.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"
#include "hal/sim/sim_rng.h"
#include "hal/sim/vehicle.h"
#include "hal/sim/world.h"

namespace kestrel::hal::sim {

struct ImuNoise {
  double attitude_sigma_rad = 0.002;   // white noise on the reported attitude (per axis)
  double attitude_bias_rad = 0.0;      // constant roll/pitch bias of the estimate
  double gyro_sigma_rad_s = 0.003;
  double gyro_bias_rad_s = 0.002;      // per-axis constant bias (drawn once, this sigma)
  double accel_sigma_m_s2 = 0.05;
  double accel_bias_m_s2 = 0.03;
};

struct RangeNoise {
  double sigma_m = 0.02;
  double min_m = 0.1, max_m = 40.0;
  double dropout_prob = 0.0;  // per sample: no return (reported out of range)
  double outlier_prob = 0.0;  // per sample: a uniformly random reading in [min, max]
};

enum class FcuMode : std::uint8_t { kHold, kOffboard };
// Which autopilot the simulated FCU plays: PX4 (OFFBOARD is custom main mode 6, refused without
// a setpoint stream; offboard loss falls back to hold) or ArduCopter (GUIDED is mode 4, accepted
// at once; without setpoints it holds position and stays in GUIDED).
enum class SimAutopilot : std::uint8_t { kPx4, kArduCopter };

struct SimFcuConfig {
  std::uint8_t sysid = 1, compid = 1;
  SimAutopilot autopilot = SimAutopilot::kPx4;
  double setpoint_timeout_s = 1.0;
  bool auto_offboard = true;
  double vel_gain = 2.5;     // 1/s: velocity loop
  double pos_gain = 1.0;     // 1/s: position loop (hold, position setpoints)
  double accel_limit_m_s2 = 6.0;
  double heartbeat_hz = 1, attitude_hz = 50, imu_hz = 50, local_position_hz = 30, distance_hz = 20;
  // What a ground station shows (ATTITUDE, GLOBAL_POSITION_INT at 4 Hz, SYS_STATUS at 1 Hz),
  // like a SITL; off in the closed-loop scenarios (their UART timing stays as it was).
  bool gcs_streams = false;
  double home_lat_deg = 47.397742, home_lon_deg = 8.545594, home_alt_m = 488.0;
  ImuNoise imu;
  RangeNoise range;
  // Ground station relayed by the FCU: MAV_CMD_USER_1 (start following, param1 = track id 0)
  // to Kestrel (component 191) at this time; < 0: never.
  double start_follow_s = -1;
  // The same command once more at this time (< 0: never): the operator re-engaging after a
  // fault that stopped following (e.g. FCU heartbeat loss disengages Kestrel).
  double restart_follow_s = -1;
};

struct SimFcuStats {
  std::uint32_t setpoints_accel = 0, setpoints_vel = 0, setpoints_other = 0, setpoints_rejected = 0;
  std::uint32_t hold_fallbacks = 0;   // offboard -> hold after setpoint timeout
  std::uint32_t commands = 0, mode_changes = 0;
  std::uint32_t heartbeats = 0, attitude = 0, imu = 0, local_position = 0, distance = 0;
  std::uint32_t tx_bytes_refused = 0;
  std::uint32_t range_outliers = 0, range_dropouts = 0;
  std::uint32_t gcs_commands = 0, acks_from_companion = 0;
};

struct FcuFaultSwitches {
  bool heartbeat_off = false;   // stop sending HEARTBEAT
  bool attitude_stale = false;  // ATTITUDE_QUATERNION keeps repeating the last sample
  bool imu_stale = false;       // HIGHRES_IMU likewise
  bool telemetry_off = false;   // all streams stop (FCU hung)
  double range_outlier_prob = -1;  // >= 0 overrides RangeNoise for the window
  double range_dropout_prob = -1;
};

class SimFcu {
 public:
  static constexpr std::size_t kTxBuf = 2048;

  void init(const SimFcuConfig& cfg, FcuLink& link, const VehicleState& s0, std::uint64_t seed);
  // One physics step at time now_ns: drain and handle received bytes, emit due telemetry.
  void step(std::int64_t now_ns, const VehicleState& truth, const World& world);
  // A ground station's command relayed to Kestrel as the scripted follow command is (system
  // 255, component 190), e.g. the simulated operator's designation (simulator.h).
  void relay_gcs_command(const mavlink::CommandLong& c);
  // The command the FCU's controllers give the airframe now.
  AccelCommand command(const VehicleState& truth) const;

  FcuMode mode() const { return mode_; }
  // The custom_mode the HEARTBEAT reports (PX4: main mode << 16 | sub mode << 24).
  std::uint32_t custom_mode() const;
  bool armed() const { return armed_; }
  const SimFcuStats& stats() const { return stats_; }
  const mavlink::ParserStats& rx_stats() const { return parser_.stats(); }
  FcuFaultSwitches& faults() { return faults_; }
  std::int64_t last_setpoint_ns() const { return last_sp_ns_; }

 private:
  void handle(const mavlink::Frame& f, std::int64_t now_ns, const VehicleState& truth);
  void handle_setpoint(const mavlink::SetPositionTargetLocalNed& m, std::int64_t now_ns, const VehicleState& truth);
  template <typename M>
  void send(const M& m);
  void enter_hold(const VehicleState& truth);
  double range_reading(const VehicleState& truth, const World& world, bool& in_range);

  SimFcuConfig cfg_;
  FcuLink* link_ = nullptr;
  mavlink::Parser parser_;
  mavlink::LinkEncoder enc_{1, 1};
  mavlink::LinkEncoder gcs_{255, 190};
  bool follow_sent_ = false, restart_sent_ = false;
  SimRng rng_;
  FcuMode mode_ = FcuMode::kHold;
  std::uint32_t hold_mode_ = 0;   // custom_mode reported in hold (POSCTL / LOITER at start)
  bool guided_holding_ = false;   // ArduCopter: GUIDED without setpoints, holding position
  bool armed_ = true;
  FcuFaultSwitches faults_{};
  SimFcuStats stats_{};
  // Setpoint in force.
  std::uint16_t sp_mask_ = 0;
  Eigen::Vector3d sp_pos_ = Eigen::Vector3d::Zero(), sp_vel_ = Eigen::Vector3d::Zero(), sp_acc_ = Eigen::Vector3d::Zero();
  double sp_yaw_ = 0, sp_yaw_rate_ = 0;
  std::int64_t last_sp_ns_ = -1;
  // Hold.
  Eigen::Vector3d hold_p_ = Eigen::Vector3d::Zero();
  double hold_yaw_ = 0;
  // Yaw setpoint in force (PX4: a yaw-rate setpoint is integrated into it; with yaw and yaw
  // rate both ignored, e.g. an acceleration-only setpoint, the last yaw setpoint is held).
  double yaw_sp_ = 0, yaw_ff_ = 0;
  std::int64_t yaw_t_ns_ = -1;
  // Streams: period (ns; 0 = off) and next due time; 0 hb, 1 att, 2 imu, 3 lpos, 4 dist,
  // 5 ATTITUDE, 6 GLOBAL_POSITION_INT, 7 SYS_STATUS (gcs_streams).
  static constexpr std::size_t kStreams = 8;
  std::array<std::int64_t, kStreams> period_ns_{};
  std::array<std::int64_t, kStreams> next_ns_{};
  void send_gcs_stream(std::size_t s, std::uint32_t time_boot_ms, const VehicleState& truth);
  // Sensor state.
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero(), accel_bias_ = Eigen::Vector3d::Zero();
  mavlink::AttitudeQuaternion last_att_{};
  mavlink::HighresImu last_imu_{};
  bool have_att_ = false, have_imu_ = false;
  std::array<std::uint8_t, kTxBuf> tx_{};
};

}  // namespace kestrel::hal::sim
