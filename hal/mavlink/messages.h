// MAVLink message structs Kestrel sends and receives, in common.xml units and names. Each has
// kId and fields(io, m): its one field list in wire order (base fields sorted by type size,
// then kExtensions and the MAVLink 2 extension fields), which pack()/unpack() and the message
// table's lengths walk (wire.h). Enum values Kestrel uses are below. No heap.
#pragma once
#include <cstdint>

#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {

// --- enums and constants (common.xml / minimal.xml) ---------------------------------------
constexpr std::uint8_t kMavTypeGcs = 6;
constexpr std::uint8_t kMavTypeOnboardController = 18;
constexpr std::uint8_t kMavAutopilotGeneric = 0;
constexpr std::uint8_t kMavAutopilotArdupilot = 3;
constexpr std::uint8_t kMavAutopilotInvalid = 8;
constexpr std::uint8_t kMavAutopilotPx4 = 12;
constexpr std::uint8_t kMavStateActive = 4;
constexpr std::uint8_t kMavModeFlagCustomModeEnabled = 1;
constexpr std::uint8_t kMavModeFlagSafetyArmed = 128;
constexpr std::uint8_t kMavFrameLocalNed = 1;
constexpr std::uint8_t kMavCompIdAutopilot1 = 1;
constexpr std::uint8_t kMavCompIdOnboardComputer = 191;
constexpr std::uint8_t kMavSensorRotationPitch270 = 25;  // facing down
constexpr std::uint8_t kMavlinkVersion = 3;

constexpr std::uint16_t kMavCmdDoSetMode = 176;
constexpr std::uint16_t kMavCmdComponentArmDisarm = 400;
constexpr std::uint16_t kMavCmdSetMessageInterval = 511;
constexpr std::uint16_t kMavCmdCameraTrackPoint = 2004;
constexpr std::uint16_t kMavCmdCameraStopTracking = 2010;
constexpr std::uint16_t kMavCmdUser1 = 31010;
constexpr std::uint16_t kMavCmdUser2 = 31011;
constexpr std::uint16_t kMavCmdUser3 = 31012;

constexpr std::uint8_t kMavResultAccepted = 0;
constexpr std::uint8_t kMavResultTemporarilyRejected = 1;
constexpr std::uint8_t kMavResultDenied = 2;
constexpr std::uint8_t kMavResultUnsupported = 3;
constexpr std::uint8_t kMavResultFailed = 4;

constexpr std::uint8_t kMavSeverityError = 3;
constexpr std::uint8_t kMavSeverityWarning = 4;
constexpr std::uint8_t kMavSeverityInfo = 6;

constexpr std::uint8_t kCameraTrackingStatusIdle = 0;
constexpr std::uint8_t kCameraTrackingStatusActive = 1;
constexpr std::uint8_t kCameraTrackingStatusError = 2;
constexpr std::uint8_t kCameraTrackingModeNone = 0;
constexpr std::uint8_t kCameraTrackingModePoint = 1;
constexpr std::uint8_t kCameraTrackingModeRectangle = 2;
constexpr std::uint8_t kCameraTrackingTargetDataInStatus = 4;

// POSITION_TARGET_TYPEMASK
constexpr std::uint16_t kTypeMaskAccelOnly = 3135;       // ignore pos, vel, yaw, yaw rate
constexpr std::uint16_t kTypeMaskAccelYawRate = 1087;    // ignore pos, vel, yaw (accel + yaw rate)
constexpr std::uint16_t kTypeMaskVelocityYawRate = 1479;  // ignore pos, accel, yaw

// --- messages ------------------------------------------------------------------------------
struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  std::uint32_t custom_mode = 0;
  std::uint8_t type = 0;
  std::uint8_t autopilot = 0;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t mavlink_version = kMavlinkVersion;
  static constexpr void fields(auto& io, auto& m) {
    io(m.custom_mode, m.type, m.autopilot, m.base_mode, m.system_status, m.mavlink_version);
  }
};

struct SetMode {
  static constexpr std::uint32_t kId = 11;
  std::uint32_t custom_mode = 0;
  std::uint8_t target_system = 0;
  std::uint8_t base_mode = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.custom_mode, m.target_system, m.base_mode);
  }
};

struct AttitudeMsg {
  static constexpr std::uint32_t kId = 30;
  std::uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0;                  // rad
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // rad/s
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.roll, m.pitch, m.yaw, m.rollspeed, m.pitchspeed, m.yawspeed);
  }
};

struct AttitudeQuaternion {
  static constexpr std::uint32_t kId = 31;
  std::uint32_t time_boot_ms = 0;
  float q1 = 1, q2 = 0, q3 = 0, q4 = 0;  // w, x, y, z (body FRD -> NED)
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  float repr_offset_q[4] = {0, 0, 0, 0};  // extension
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.q1, m.q2, m.q3, m.q4, m.rollspeed, m.pitchspeed, m.yawspeed,
       kExtensions, m.repr_offset_q);
  }
};

struct LocalPositionNed {
  static constexpr std::uint32_t kId = 32;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz);
  }
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0, param5 = 0, param6 = 0, param7 = 0;
  std::uint16_t command = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t confirmation = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7, m.command,
       m.target_system, m.target_component, m.confirmation);
  }
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  std::uint8_t progress = 0;        // extensions from here
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.command, m.result, kExtensions, m.progress, m.result_param2, m.target_system,
       m.target_component);
  }
};

// The setpoint shared by SET_POSITION_TARGET_LOCAL_NED (the command) and
// POSITION_TARGET_LOCAL_NED (the autopilot's report of it); each lists its own wire order.
struct LocalNedTarget {
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, afx = 0, afy = 0, afz = 0, yaw = 0, yaw_rate = 0;
  std::uint16_t type_mask = 0;
  std::uint8_t coordinate_frame = 0;
};

struct SetPositionTargetLocalNed : LocalNedTarget {
  static constexpr std::uint32_t kId = 84;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw, m.yaw_rate,
       m.type_mask, m.target_system, m.target_component, m.coordinate_frame);
  }
};

struct PositionTargetLocalNed : LocalNedTarget {
  static constexpr std::uint32_t kId = 85;
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw, m.yaw_rate,
       m.type_mask, m.coordinate_frame);
  }
};

struct HighresImu {
  static constexpr std::uint32_t kId = 105;
  std::uint64_t time_usec = 0;
  float xacc = 0, yacc = 0, zacc = 0;     // m/s^2
  float xgyro = 0, ygyro = 0, zgyro = 0;  // rad/s
  float xmag = 0, ymag = 0, zmag = 0;     // gauss
  float abs_pressure = 0, diff_pressure = 0, pressure_alt = 0, temperature = 0;
  std::uint16_t fields_updated = 0;
  std::uint8_t id = 0;  // extension
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_usec, m.xacc, m.yacc, m.zacc, m.xgyro, m.ygyro, m.zgyro, m.xmag, m.ymag, m.zmag,
       m.abs_pressure, m.diff_pressure, m.pressure_alt, m.temperature, m.fields_updated,
       kExtensions, m.id);
  }
};

struct DistanceSensor {
  static constexpr std::uint32_t kId = 132;
  std::uint32_t time_boot_ms = 0;
  std::uint16_t min_distance = 0;      // cm
  std::uint16_t max_distance = 0;      // cm
  std::uint16_t current_distance = 0;  // cm
  std::uint8_t type = 0;
  std::uint8_t id = 0;
  std::uint8_t orientation = 0;
  std::uint8_t covariance = 0;
  float horizontal_fov = 0;            // extensions from here
  float vertical_fov = 0;
  float quaternion[4] = {0, 0, 0, 0};
  std::uint8_t signal_quality = 0;     // 0 unknown, 1 invalid .. 100 perfect
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.min_distance, m.max_distance, m.current_distance, m.type, m.id,
       m.orientation, m.covariance, kExtensions, m.horizontal_fov, m.vertical_fov, m.quaternion,
       m.signal_quality);
  }
};

struct ExtendedSysState {
  static constexpr std::uint32_t kId = 245;
  std::uint8_t vtol_state = 0;
  std::uint8_t landed_state = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.vtol_state, m.landed_state);
  }
};

struct DebugVect {
  static constexpr std::uint32_t kId = 250;
  std::uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;
  char name[11] = {};  // 10 on the wire + NUL
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_usec, m.x, m.y, m.z, m.name);
  }
};

struct StatusText {
  static constexpr std::uint32_t kId = 253;
  std::uint8_t severity = 0;
  char text[51] = {};  // 50 on the wire + NUL
  std::uint16_t id = 0;        // extensions
  std::uint8_t chunk_seq = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.severity, m.text, kExtensions, m.id, m.chunk_seq);
  }
};

struct CameraTrackingImageStatus {
  static constexpr std::uint32_t kId = 275;
  float point_x = 0, point_y = 0, radius = 0;  // normalized 0..1 of the image; NaN unknown
  float rec_top_x = 0, rec_top_y = 0, rec_bottom_x = 0, rec_bottom_y = 0;
  std::uint8_t tracking_status = 0;
  std::uint8_t tracking_mode = 0;
  std::uint8_t target_data = 0;
  std::uint8_t camera_device_id = 0;  // extension
  static constexpr void fields(auto& io, auto& m) {
    io(m.point_x, m.point_y, m.radius, m.rec_top_x, m.rec_top_y, m.rec_bottom_x,
       m.rec_bottom_y, m.tracking_status, m.tracking_mode, m.target_data, kExtensions,
       m.camera_device_id);
  }
};

}  // namespace kestrel::hal::mavlink
