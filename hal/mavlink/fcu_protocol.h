// FCU protocol: Kestrel as a MAVLink onboard computer (component 191, MAV_TYPE_ONBOARD_CONTROLLER)
// on the vehicle's system id, talking to a PX4 or ArduPilot autopilot over an FcuLink.
//  - HEARTBEAT at 1 Hz; FCU loss (no autopilot HEARTBEAT for fcu_timeout_ns, 3 s) reported by
//    link_state() / lost_events(); streams re-requested when the FCU comes back.
//  - Streams: MAV_CMD_SET_MESSAGE_INTERVAL (511, via COMMAND_LONG) for ATTITUDE_QUATERNION,
//    HIGHRES_IMU, LOCAL_POSITION_NED, DISTANCE_SENSOR, one at a time, retried until ACCEPTED.
//  - Setpoints: SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED, acceleration-only
//    (type_mask 3135) or velocity + yaw rate (type_mask 1479). dry_run never sends one.
//  - Mode/arming only if the config allows: MAV_CMD_DO_SET_MODE (176) with PX4 custom main mode
//    OFFBOARD (6) or ArduPilot Copter GUIDED (4); MAV_CMD_COMPONENT_ARM_DISARM (400).
//  - Ground commands (COMMAND_LONG addressed to us, answered with COMMAND_ACK):
//      MAV_CMD_USER_1 (31010) start following; param1 = track id (0: let selection choose)
//      MAV_CMD_USER_2 (31011) stop following
//      MAV_CMD_USER_3 (31012) select track by id; param1 = track id (>= 1)
//      MAV_CMD_CAMERA_TRACK_POINT (2004) select the track nearest to (param1, param2) in 0..1
//      MAV_CMD_CAMERA_STOP_TRACKING (2010) stop following
//    Unknown commands addressed to component 191 get MAV_RESULT_UNSUPPORTED.
//  - Publishing: followed target as CAMERA_TRACKING_IMAGE_STATUS, tracks as DEBUG_VECT.
//  - Telemetry decoded into plain structs; t_ns is the sample's own time (time_boot_ms /
//    time_usec) mapped onto Kestrel's Clock by FcuClockSync (fcu_clock_sync.h), rx_ns the
//    reception time; with FcuConfig::time_sync false t_ns is the reception time.
// Security (hostile bytes on the link):
//  - Pinning: the autopilot is adopted only from a HEARTBEAT of component fcu_component_id with
//    autopilot PX4 or ArduPilot (and, if FcuConfig::system_id is set, that system id); from then
//    on no other system id or autopilot type is taken as the FCU (counted as foreign_heartbeats).
//  - Commands pass CommandGate (command_gate.h): allow-list, broadcast, MAVLink 1, signing;
//    refusals are not acknowledged, they are counted (FcuStats::commands_refused, refused_by)
//    and the last one kept (last_refusal()) for the health task to log.
//  - Signing (signing.h): with a key, received frames are verified before anything reads them
//    and every frame sent is signed.
//  - Sample times the Clock cannot represent (HIGHRES_IMU time_usec above kMaxFcuTimeUs) are
//    refused (FcuStats::bad_times) instead of overflowing.
// Capacity: kMaxCommands queued ground commands, kTxQueue bytes of unsent frames, at most
// kMaxRxPerPoll bytes drained per poll_rx(). No heap; every call is bounded.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/interfaces/fcu_link.h"
#include "hal/mavlink/command_dedup.h"
#include "hal/mavlink/command_gate.h"
#include "hal/mavlink/fcu_clock_sync.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"
#include "hal/mavlink/signing.h"
#include "hal/mavlink/tlog.h"
#include "rtos_shim/clock/clock.h"
#include "rtos_shim/containers/ring_buffer.h"

namespace kestrel::hal::mavlink {

enum class FcuStatus : std::uint8_t {
  kOk = 0,
  kDryRun,        // dry_run: setpoint accepted and dropped, nothing sent
  kNotConnected,  // no autopilot heartbeat (or its system id / flavour unknown yet)
  kNotPermitted,  // the config forbids it (mode switch, arming)
  kInvalid,       // NaN/inf or out-of-range input
  kTxFull,        // transmit queue full: frame dropped
};

const char* to_string(FcuStatus s);

enum class AutopilotKind : std::uint8_t { kUnknown, kPx4, kArduPilot };
enum class LinkState : std::uint8_t { kNeverSeen, kAlive, kLost };

struct FcuConfig {
  std::uint8_t system_id = 0;  // vehicle's system id; 0 = adopt it from the first autopilot heartbeat
  std::uint8_t component_id = kMavCompIdOnboardComputer;
  std::uint8_t fcu_component_id = kMavCompIdAutopilot1;
  bool dry_run = true;             // never send setpoints
  bool allow_mode_switch = false;  // may request OFFBOARD / GUIDED
  bool allow_arm = false;          // may arm / disarm
  std::int64_t heartbeat_period_ns = 1 * rt::kNsPerS;
  std::int64_t fcu_timeout_ns = 3 * rt::kNsPerS;
  // Stamp telemetry with the FCU's own sample times mapped to Kestrel's clock (FcuClockSync)
  // instead of the reception time.
  bool time_sync = true;
  std::int64_t request_retry_ns = 1 * rt::kNsPerS;
  int max_request_tries = 5;
  float attitude_rate_hz = 50;
  float imu_rate_hz = 50;
  float local_position_rate_hz = 30;
  float distance_rate_hz = 20;
  std::int64_t tlog_offset_us = 0;  // added to Clock time for .tlog stamps (e.g. Unix epoch)
  std::int64_t unix_offset_us = 0;  // Clock time + this = Unix time (signing timestamps)
  CommandGateConfig gate;           // who may command
  SigningConfig signing;            // MAVLink 2 signing (off without a key)
};

// kAccelerationYawRate: acceleration + yaw rate (type_mask 1087), the follow law's accel output
// with its heading command (eqs. 16-19); kAcceleration alone drops the heading.
enum class SetpointMode : std::uint8_t { kNone, kAcceleration, kVelocityYawRate, kAccelerationYawRate };

// Plain setpoint the app fills from the controller's output.
struct SetpointInput {
  SetpointMode mode = SetpointMode::kNone;
  float accel_ned_m_s2[3] = {0, 0, 0};  // kAcceleration
  float vel_ned_m_s[3] = {0, 0, 0};     // kVelocityYawRate
  float yaw_rate_rad_s = 0;             // kVelocityYawRate, kAccelerationYawRate
};

struct FcuHeartbeat {
  bool seen = false;
  std::int64_t t_ns = 0;
  std::uint8_t sysid = 0, compid = 0, type = 0, autopilot = 0, base_mode = 0, system_status = 0;
  std::uint32_t custom_mode = 0;
  AutopilotKind kind = AutopilotKind::kUnknown;
  bool armed = false;
  bool offboard = false;  // PX4 OFFBOARD or ArduPilot GUIDED
};

struct FcuAttitude {
  float q_nb[4] = {1, 0, 0, 0};  // w, x, y, z
  float rates_body_rad_s[3] = {0, 0, 0};
  std::uint32_t time_boot_ms = 0;
  std::int64_t t_ns = 0;   // sample time on Kestrel's clock
  std::int64_t rx_ns = 0;  // reception time
  std::uint32_t seq = 0;
  bool valid = false;
};

struct FcuImu {
  float accel_m_s2[3] = {0, 0, 0};
  float gyro_rad_s[3] = {0, 0, 0};
  std::uint64_t time_usec = 0;
  std::int64_t t_ns = 0;   // sample time on Kestrel's clock
  std::int64_t rx_ns = 0;  // reception time
  std::uint32_t seq = 0;
  bool valid = false;
};

struct FcuLocalPosition {
  float pos_ned_m[3] = {0, 0, 0};
  float vel_ned_m_s[3] = {0, 0, 0};
  std::uint32_t time_boot_ms = 0;
  std::int64_t t_ns = 0;   // sample time on Kestrel's clock
  std::int64_t rx_ns = 0;  // reception time
  std::uint32_t seq = 0;
  bool valid = false;
};

struct FcuDistance {
  float distance_m = 0, min_m = 0, max_m = 0;
  std::uint8_t orientation = 0;
  std::uint8_t quality = 255;  // 0..100, 255 unknown
  bool in_range = false;
  std::uint32_t time_boot_ms = 0;
  std::int64_t t_ns = 0;   // sample time on Kestrel's clock
  std::int64_t rx_ns = 0;  // reception time
  std::uint32_t seq = 0;
  bool valid = false;  // any sample received
};

enum class GroundCommandType : std::uint8_t { kStartFollow, kStopFollow, kSelectTrack, kSelectAtPoint, kSelectInBox };

struct GroundCommand {
  GroundCommandType type = GroundCommandType::kStopFollow;
  std::uint32_t track_id = 0;   // kStartFollow (0 = any), kSelectTrack
  float x01 = 0, y01 = 0;       // kSelectAtPoint, image coordinates 0..1; kSelectInBox top left
  float x1_01 = 0, y1_01 = 0;   // kSelectInBox bottom right
  bool engage = false;          // kSelectAtPoint / kSelectInBox: and follow it (camera tracking)
  std::int64_t t_ns = 0;
  std::uint8_t from_sysid = 0, from_compid = 0;
};

// Followed target for CAMERA_TRACKING_IMAGE_STATUS, image coordinates normalized 0..1.
struct TargetImageStatus {
  bool active = false;  // false: tracking idle (fields ignored)
  float point_x = 0, point_y = 0, radius = 0;
  float top_x = 0, top_y = 0, bottom_x = 0, bottom_y = 0;
};

// CAMERA_TRACKING_IMAGE_STATUS for t: ACTIVE (rectangle, values in status) or IDLE (NaN fields).
CameraTrackingImageStatus tracking_status_message(const TargetImageStatus& t);

struct FcuStats {
  std::uint32_t tx_frames = 0;
  std::uint32_t tx_dropped = 0;  // queue full
  std::uint32_t setpoints_sent = 0;
  std::uint32_t setpoints_dry_run = 0;
  std::uint32_t commands_accepted = 0;
  std::uint32_t commands_rejected = 0;
  std::uint32_t stream_requests_sent = 0;
  std::uint32_t streams_failed = 0;
  std::uint32_t lost_events = 0;
  std::uint32_t bad_times = 0;           // samples with a time the Clock cannot represent
  std::uint32_t foreign_heartbeats = 0;  // autopilot-component heartbeats not from the pinned FCU
  std::uint32_t commands_refused = 0;    // CommandGate refusals (all reasons)
  std::uint32_t refused_by[kCommandVerdictCount] = {};  // by CommandVerdict
  std::uint32_t frames_refused_signing = 0;  // unsigned (while required), bad signature, replay
};

struct CommandRefusal {
  CommandVerdict verdict = CommandVerdict::kAccept;
  std::uint16_t command = 0;
  std::uint8_t sysid = 0, compid = 0;
  std::int64_t t_ns = 0;
};

// Sees every frame on the FCU link (the GCS side: camera component, parameters, forwarding).
class FcuObserver {
 public:
  virtual ~FcuObserver() = default;
  virtual void on_rx_frame(const Frame& f) = 0;                                          // read from it
  virtual void on_tx_frame(std::uint32_t msgid, const std::uint8_t* frame, std::size_t n) = 0;  // queued on it
};

class FcuProtocol {
 public:
  static constexpr std::size_t kMaxCommands = 8;
  static constexpr std::size_t kTxQueue = 2048;
  static constexpr std::size_t kMaxRxPerPoll = 4096;
  static constexpr std::size_t kStreamCount = 4;
  // Largest FCU sample time in us accepted (2^52 us, 142 years): its ns value and the clock-sync
  // arithmetic on it stay far inside int64.
  static constexpr std::uint64_t kMaxFcuTimeUs = std::uint64_t{1} << 52;

  FcuProtocol(FcuLink& link, const rt::Clock& clock, const FcuConfig& cfg,
              TlogWriter* tlog = nullptr);

  // The heartbeat is due from t_ns on (default: the time of construction). An application that
  // is recorded passes its start time (a logged clock read): a replay then sends its heartbeats
  // in the same cycles, however long the live construction took.
  void start_schedule(std::int64_t t_ns) { next_hb_ns_ = t_ns; }
  void poll_rx();  // drain the link, parse, update telemetry, answer commands
  void step_tx();  // heartbeat when due, stream requests, FCU-loss bookkeeping, flush tx

  FcuStatus send_setpoint(const SetpointInput& sp);
  FcuStatus publish_target(const TargetImageStatus& t);
  FcuStatus publish_track_debug(std::uint32_t track_id, float x, float y, float z);
  FcuStatus send_statustext(std::uint8_t severity, const char* text);
  FcuStatus request_offboard();
  // MAV_CMD_DO_SET_MODE with custom mode `mode` (PX4: main mode, `sub_mode` its sub mode;
  // ArduPilot: the vehicle's mode number, sub_mode unused). Gated like request_offboard().
  FcuStatus request_custom_mode(std::uint32_t mode, std::uint32_t sub_mode = 0);
  FcuStatus request_arm(bool arm);

  bool pop_command(GroundCommand& out) { return commands_.pop_into(out) == rt::Status::kOk; }
  // A command taken by another component of Kestrel (camera protocol): queued like ours.
  bool push_command(const GroundCommand& g) { return commands_.push(g) == rt::Status::kOk; }
  // Queues an encoded frame (another component's, or forwarded) on the FCU link and the .tlog.
  FcuStatus send_raw(const std::uint8_t* frame, std::size_t n);
  void set_observer(FcuObserver* o) { observer_ = o; }
  // A COMMAND_LONG that arrived over another link (a GCS over UDP): the same checks and
  // handling as one read from the FCU link (its ack goes out on the FCU link and to observers).
  void handle_command_frame(const Frame& f) {
    if (f.msgid == CommandLong::kId) handle_command(f);
  }

  LinkState link_state() const { return link_state_; }
  bool fcu_alive() const { return link_state_ == LinkState::kAlive; }
  bool streams_configured() const { return stream_index_ >= kStreamCount; }
  std::uint8_t system_id() const { return enc_.sysid(); }
  const FcuHeartbeat& heartbeat() const { return hb_; }
  const FcuAttitude& attitude() const { return att_; }
  const FcuImu& imu() const { return imu_; }
  const FcuLocalPosition& local_position() const { return lpos_; }
  const FcuDistance& distance() const { return dist_; }
  const FcuStats& stats() const { return stats_; }
  const ParserStats& rx_stats() const { return parser_.stats(); }
  // Result of the last COMMAND_ACK the FCU sent for DO_SET_MODE / ARM_DISARM (255: none yet).
  std::uint8_t last_mode_ack() const { return mode_ack_; }
  std::uint8_t last_arm_ack() const { return arm_ack_; }
  const CommandRefusal& last_refusal() const { return last_refusal_; }
  SignatureCheck last_signature_refusal() const { return last_sig_refusal_; }
  // System id of the pinned autopilot (0: none yet).
  std::uint8_t pinned_sysid() const { return pinned_autopilot_ != 0 ? hb_.sysid : 0; }

  // Who may command (CommandGate): true to obey a command frame; a refusal is counted.
  // own_compid: the component of Kestrel's the frame is for (default: the onboard component;
  // the camera component's commands and parameters pass through the same gate).
  bool gate_command(const Frame& f, std::uint16_t command, std::uint8_t target_system,
                    std::uint8_t target_component, std::uint8_t own_compid = 0);

 private:
  template <typename M>
  FcuStatus send(const M& m);
  FcuStatus send_command(std::uint16_t command, const float (&params)[7]);
  FcuStatus queue(std::uint32_t msgid, const std::uint8_t* buf, std::size_t n);
  void flush_tx();
  void handle(const Frame& f);
  void handle_heartbeat(const Frame& f);
  void handle_command(const Frame& f);
  void handle_ack(const Frame& f);
  void ack(const CommandLong& c, std::uint8_t from_sys, std::uint8_t from_comp, std::uint8_t result);
  // CommandGate for a received command; false (counted, recorded) when it must not be obeyed.
  void step_streams(std::int64_t now);
  bool from_fcu(const Frame& f) const;
  // time_boot_ms of a sample read at now -> its time on Kestrel's clock (mid of the ms).
  std::int64_t stamp_ms(std::uint32_t time_boot_ms, std::int64_t now);
  std::uint64_t tlog_time_us() const;

  FcuLink& link_;
  const rt::Clock& clock_;
  FcuConfig cfg_;
  TlogWriter* tlog_;
  Parser parser_;
  LinkEncoder enc_;
  std::array<std::uint8_t, kTxQueue> tx_{};
  std::size_t tx_n_ = 0;
  rt::RingBuffer<GroundCommand, kMaxCommands> commands_;
  LinkState link_state_ = LinkState::kNeverSeen;
  std::int64_t last_fcu_hb_ns_ = 0;
  std::int64_t next_hb_ns_ = 0;
  std::size_t stream_index_ = 0;
  int stream_tries_ = 0;
  std::int64_t stream_next_ns_ = 0;
  bool stream_waiting_ = false;
  std::uint8_t mode_ack_ = 255;
  std::uint8_t arm_ack_ = 255;
  FcuHeartbeat hb_;
  FcuAttitude att_;
  FcuImu imu_;
  FcuLocalPosition lpos_;
  FcuDistance dist_;
  FcuClockSync sync_ms_;  // time_boot_ms (attitude, local position, distance)
  FcuClockSync sync_us_;  // HIGHRES_IMU time_usec (its own time base on some autopilots)
  FcuStats stats_;
  CommandDedup dedup_;
  FcuObserver* observer_ = nullptr;
  CommandGate gate_;
  SigningContext signing_;
  std::uint8_t pinned_autopilot_ = 0;  // MAV_AUTOPILOT of the pinned FCU (0: not pinned)
  CommandRefusal last_refusal_;
  SignatureCheck last_sig_refusal_ = SignatureCheck::kNotChecked;
};

}  // namespace kestrel::hal::mavlink
