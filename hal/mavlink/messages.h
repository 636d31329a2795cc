// MAVLink message structs Kestrel sends and receives, in common.xml units and names. Each has
// kId, pack() writing the full (max-length) payload in wire order (fields sorted by type size,
// extensions last, little-endian) and unpack() reading a payload that the parser has zero-filled
// to the maximum length (so truncated and extension fields read as 0). Enum values Kestrel
// uses are below. No heap.
#pragma once
#include <cstdint>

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
  void pack(std::uint8_t* p) const;
  static Heartbeat unpack(const std::uint8_t* p);
};

struct SetMode {
  static constexpr std::uint32_t kId = 11;
  std::uint32_t custom_mode = 0;
  std::uint8_t target_system = 0;
  std::uint8_t base_mode = 0;
  void pack(std::uint8_t* p) const;
  static SetMode unpack(const std::uint8_t* p);
};

struct AttitudeMsg {
  static constexpr std::uint32_t kId = 30;
  std::uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0;                  // rad
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // rad/s
  void pack(std::uint8_t* p) const;
  static AttitudeMsg unpack(const std::uint8_t* p);
};

struct AttitudeQuaternion {
  static constexpr std::uint32_t kId = 31;
  std::uint32_t time_boot_ms = 0;
  float q1 = 1, q2 = 0, q3 = 0, q4 = 0;  // w, x, y, z (body FRD -> NED)
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  float repr_offset_q[4] = {0, 0, 0, 0};  // extension
  void pack(std::uint8_t* p) const;
  static AttitudeQuaternion unpack(const std::uint8_t* p);
};

struct LocalPositionNed {
  static constexpr std::uint32_t kId = 32;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;
  void pack(std::uint8_t* p) const;
  static LocalPositionNed unpack(const std::uint8_t* p);
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0, param5 = 0, param6 = 0, param7 = 0;
  std::uint16_t command = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t confirmation = 0;
  void pack(std::uint8_t* p) const;
  static CommandLong unpack(const std::uint8_t* p);
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  std::uint8_t progress = 0;        // extensions from here
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  void pack(std::uint8_t* p) const;
  static CommandAck unpack(const std::uint8_t* p);
};

struct SetPositionTargetLocalNed {
  static constexpr std::uint32_t kId = 84;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, afx = 0, afy = 0, afz = 0, yaw = 0, yaw_rate = 0;
  std::uint16_t type_mask = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t coordinate_frame = 0;
  void pack(std::uint8_t* p) const;
  static SetPositionTargetLocalNed unpack(const std::uint8_t* p);
};

struct PositionTargetLocalNed {
  static constexpr std::uint32_t kId = 85;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, afx = 0, afy = 0, afz = 0, yaw = 0, yaw_rate = 0;
  std::uint16_t type_mask = 0;
  std::uint8_t coordinate_frame = 0;
  void pack(std::uint8_t* p) const;
  static PositionTargetLocalNed unpack(const std::uint8_t* p);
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
  void pack(std::uint8_t* p) const;
  static HighresImu unpack(const std::uint8_t* p);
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
  void pack(std::uint8_t* p) const;
  static DistanceSensor unpack(const std::uint8_t* p);
};

struct ExtendedSysState {
  static constexpr std::uint32_t kId = 245;
  std::uint8_t vtol_state = 0;
  std::uint8_t landed_state = 0;
  void pack(std::uint8_t* p) const;
  static ExtendedSysState unpack(const std::uint8_t* p);
};

struct DebugVect {
  static constexpr std::uint32_t kId = 250;
  std::uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;
  char name[11] = {};  // 10 on the wire + NUL
  void pack(std::uint8_t* p) const;
  static DebugVect unpack(const std::uint8_t* p);
};

struct StatusText {
  static constexpr std::uint32_t kId = 253;
  std::uint8_t severity = 0;
  char text[51] = {};  // 50 on the wire + NUL
  std::uint16_t id = 0;        // extensions
  std::uint8_t chunk_seq = 0;
  void pack(std::uint8_t* p) const;
  static StatusText unpack(const std::uint8_t* p);
};

struct CameraTrackingImageStatus {
  static constexpr std::uint32_t kId = 275;
  float point_x = 0, point_y = 0, radius = 0;  // normalized 0..1 of the image; NaN unknown
  float rec_top_x = 0, rec_top_y = 0, rec_bottom_x = 0, rec_bottom_y = 0;
  std::uint8_t tracking_status = 0;
  std::uint8_t tracking_mode = 0;
  std::uint8_t target_data = 0;
  std::uint8_t camera_device_id = 0;  // extension
  void pack(std::uint8_t* p) const;
  static CameraTrackingImageStatus unpack(const std::uint8_t* p);
};

}  // namespace kestrel::hal::mavlink
