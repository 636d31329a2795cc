// MAVLink messages of the ground-station side (common.xml): the parameter protocol, COMMAND_INT,
// the camera protocol's CAMERA_INFORMATION, and the vehicle overview a GCS shows (SYS_STATUS,
// GLOBAL_POSITION_INT). Same conventions as messages.h: one field list in wire order each. No heap.
#pragma once
#include <cstdint>

#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {

constexpr std::uint8_t kMavTypeCamera = 30;
constexpr std::uint8_t kMavCompIdCamera = 100;  // MAV_COMP_ID_CAMERA (100..105: CAMERA..CAMERA6)
constexpr std::uint8_t kMavStateStandby = 3;

constexpr std::uint16_t kMavCmdRequestMessage = 512;
constexpr std::uint16_t kMavCmdRequestCameraInformation = 521;
constexpr std::uint16_t kMavCmdCameraTrackRectangle = 2005;

// CAMERA_CAP_FLAGS
constexpr std::uint32_t kCameraCapFlagsHasTrackingPoint = 512;
constexpr std::uint32_t kCameraCapFlagsHasTrackingRectangle = 1024;

constexpr std::uint8_t kMavParamTypeReal32 = 9;

struct SysStatus {
  static constexpr std::uint32_t kId = 1;
  std::uint32_t onboard_control_sensors_present = 0;
  std::uint32_t onboard_control_sensors_enabled = 0;
  std::uint32_t onboard_control_sensors_health = 0;
  std::uint16_t load = 0;              // d%
  std::uint16_t voltage_battery = 0;   // mV (UINT16_MAX unknown)
  std::int16_t current_battery = -1;   // cA (-1 unknown)
  std::uint16_t drop_rate_comm = 0, errors_comm = 0;
  std::uint16_t errors_count1 = 0, errors_count2 = 0, errors_count3 = 0, errors_count4 = 0;
  std::int8_t battery_remaining = -1;  // % (-1 unknown)
  std::uint32_t present_extended = 0, enabled_extended = 0, health_extended = 0;  // extensions
  static constexpr void fields(auto& io, auto& m) {
    io(m.onboard_control_sensors_present, m.onboard_control_sensors_enabled,
       m.onboard_control_sensors_health, m.load, m.voltage_battery, m.current_battery,
       m.drop_rate_comm, m.errors_comm, m.errors_count1, m.errors_count2, m.errors_count3,
       m.errors_count4, m.battery_remaining, kExtensions, m.present_extended, m.enabled_extended,
       m.health_extended);
  }
};

struct ParamRequestRead {
  static constexpr std::uint32_t kId = 20;
  std::int16_t param_index = -1;  // -1: use param_id
  std::uint8_t target_system = 0, target_component = 0;
  char param_id[17] = {};  // 16 on the wire + NUL
  static constexpr void fields(auto& io, auto& m) {
    io(m.param_index, m.target_system, m.target_component, m.param_id);
  }
};

struct ParamRequestList {
  static constexpr std::uint32_t kId = 21;
  std::uint8_t target_system = 0, target_component = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.target_system, m.target_component);
  }
};

struct ParamValue {
  static constexpr std::uint32_t kId = 22;
  float param_value = 0;
  std::uint16_t param_count = 0, param_index = 0;
  char param_id[17] = {};
  std::uint8_t param_type = kMavParamTypeReal32;
  static constexpr void fields(auto& io, auto& m) {
    io(m.param_value, m.param_count, m.param_index, m.param_id, m.param_type);
  }
};

struct ParamSet {
  static constexpr std::uint32_t kId = 23;
  float param_value = 0;
  std::uint8_t target_system = 0, target_component = 0;
  char param_id[17] = {};
  std::uint8_t param_type = kMavParamTypeReal32;
  static constexpr void fields(auto& io, auto& m) {
    io(m.param_value, m.target_system, m.target_component, m.param_id, m.param_type);
  }
};

struct GlobalPositionInt {
  static constexpr std::uint32_t kId = 33;
  std::uint32_t time_boot_ms = 0;
  std::int32_t lat = 0, lon = 0;           // degE7
  std::int32_t alt = 0, relative_alt = 0;  // mm
  std::int16_t vx = 0, vy = 0, vz = 0;     // cm/s
  std::uint16_t hdg = 65535;               // cdeg, UINT16_MAX unknown
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.lat, m.lon, m.alt, m.relative_alt, m.vx, m.vy, m.vz, m.hdg);
  }
};

struct CommandInt {
  static constexpr std::uint32_t kId = 75;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0;
  std::int32_t x = 0, y = 0;
  float z = 0;
  std::uint16_t command = 0;
  std::uint8_t target_system = 0, target_component = 0;
  std::uint8_t frame = 0, current = 0, autocontinue = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z, m.command, m.target_system,
       m.target_component, m.frame, m.current, m.autocontinue);
  }
};

struct CameraInformation {
  static constexpr std::uint32_t kId = 259;
  std::uint32_t time_boot_ms = 0;
  std::uint32_t firmware_version = 0;
  float focal_length = 0, sensor_size_h = 0, sensor_size_v = 0;  // mm; NaN unknown
  std::uint32_t flags = 0;                                       // CAMERA_CAP_FLAGS
  std::uint16_t resolution_h = 0, resolution_v = 0;
  std::uint16_t cam_definition_version = 0;
  std::uint8_t vendor_name[32] = {};
  std::uint8_t model_name[32] = {};
  std::uint8_t lens_id = 0;
  char cam_definition_uri[141] = {};  // 140 on the wire + NUL
  std::uint8_t gimbal_device_id = 0;  // extensions
  std::uint8_t camera_device_id = 0;
  static constexpr void fields(auto& io, auto& m) {
    io(m.time_boot_ms, m.firmware_version, m.focal_length, m.sensor_size_h, m.sensor_size_v,
       m.flags, m.resolution_h, m.resolution_v, m.cam_definition_version, m.vendor_name,
       m.model_name, m.lens_id, m.cam_definition_uri, kExtensions, m.gimbal_device_id,
       m.camera_device_id);
  }
};

}  // namespace kestrel::hal::mavlink
