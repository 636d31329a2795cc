#include "hal/mavlink/messages_gcs.h"

#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {
using namespace wire;

void SysStatus::pack(std::uint8_t* p) const {
  put_u32(p + 0, onboard_control_sensors_present);
  put_u32(p + 4, onboard_control_sensors_enabled);
  put_u32(p + 8, onboard_control_sensors_health);
  put_u16(p + 12, load);
  put_u16(p + 14, voltage_battery);
  put_i16(p + 16, current_battery);
  put_u16(p + 18, drop_rate_comm);
  put_u16(p + 20, errors_comm);
  put_u16(p + 22, errors_count1);
  put_u16(p + 24, errors_count2);
  put_u16(p + 26, errors_count3);
  put_u16(p + 28, errors_count4);
  put_u8(p + 30, static_cast<std::uint8_t>(battery_remaining));
  put_u32(p + 31, present_extended);
  put_u32(p + 35, enabled_extended);
  put_u32(p + 39, health_extended);
}
SysStatus SysStatus::unpack(const std::uint8_t* p) {
  SysStatus m;
  m.onboard_control_sensors_present = get_u32(p + 0);
  m.onboard_control_sensors_enabled = get_u32(p + 4);
  m.onboard_control_sensors_health = get_u32(p + 8);
  m.load = get_u16(p + 12);
  m.voltage_battery = get_u16(p + 14);
  m.current_battery = get_i16(p + 16);
  m.drop_rate_comm = get_u16(p + 18);
  m.errors_comm = get_u16(p + 20);
  m.errors_count1 = get_u16(p + 22);
  m.errors_count2 = get_u16(p + 24);
  m.errors_count3 = get_u16(p + 26);
  m.errors_count4 = get_u16(p + 28);
  m.battery_remaining = static_cast<std::int8_t>(get_u8(p + 30));
  m.present_extended = get_u32(p + 31);
  m.enabled_extended = get_u32(p + 35);
  m.health_extended = get_u32(p + 39);
  return m;
}

void ParamRequestRead::pack(std::uint8_t* p) const {
  put_i16(p + 0, param_index);
  put_u8(p + 2, target_system);
  put_u8(p + 3, target_component);
  put_chars(p + 4, param_id, 16);
}
ParamRequestRead ParamRequestRead::unpack(const std::uint8_t* p) {
  ParamRequestRead m;
  m.param_index = get_i16(p + 0);
  m.target_system = get_u8(p + 2);
  m.target_component = get_u8(p + 3);
  get_chars(p + 4, m.param_id, 16);
  return m;
}

void ParamRequestList::pack(std::uint8_t* p) const {
  put_u8(p + 0, target_system);
  put_u8(p + 1, target_component);
}
ParamRequestList ParamRequestList::unpack(const std::uint8_t* p) {
  ParamRequestList m;
  m.target_system = get_u8(p + 0);
  m.target_component = get_u8(p + 1);
  return m;
}

void ParamValue::pack(std::uint8_t* p) const {
  put_f32(p + 0, param_value);
  put_u16(p + 4, param_count);
  put_u16(p + 6, param_index);
  put_chars(p + 8, param_id, 16);
  put_u8(p + 24, param_type);
}
ParamValue ParamValue::unpack(const std::uint8_t* p) {
  ParamValue m;
  m.param_value = get_f32(p + 0);
  m.param_count = get_u16(p + 4);
  m.param_index = get_u16(p + 6);
  get_chars(p + 8, m.param_id, 16);
  m.param_type = get_u8(p + 24);
  return m;
}

void ParamSet::pack(std::uint8_t* p) const {
  put_f32(p + 0, param_value);
  put_u8(p + 4, target_system);
  put_u8(p + 5, target_component);
  put_chars(p + 6, param_id, 16);
  put_u8(p + 22, param_type);
}
ParamSet ParamSet::unpack(const std::uint8_t* p) {
  ParamSet m;
  m.param_value = get_f32(p + 0);
  m.target_system = get_u8(p + 4);
  m.target_component = get_u8(p + 5);
  get_chars(p + 6, m.param_id, 16);
  m.param_type = get_u8(p + 22);
  return m;
}

void GlobalPositionInt::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_i32(p + 4, lat);
  put_i32(p + 8, lon);
  put_i32(p + 12, alt);
  put_i32(p + 16, relative_alt);
  put_i16(p + 20, vx);
  put_i16(p + 22, vy);
  put_i16(p + 24, vz);
  put_u16(p + 26, hdg);
}
GlobalPositionInt GlobalPositionInt::unpack(const std::uint8_t* p) {
  GlobalPositionInt m;
  m.time_boot_ms = get_u32(p + 0);
  m.lat = get_i32(p + 4);
  m.lon = get_i32(p + 8);
  m.alt = get_i32(p + 12);
  m.relative_alt = get_i32(p + 16);
  m.vx = get_i16(p + 20);
  m.vy = get_i16(p + 22);
  m.vz = get_i16(p + 24);
  m.hdg = get_u16(p + 26);
  return m;
}

void CommandInt::pack(std::uint8_t* p) const {
  put_f32(p + 0, param1);
  put_f32(p + 4, param2);
  put_f32(p + 8, param3);
  put_f32(p + 12, param4);
  put_i32(p + 16, x);
  put_i32(p + 20, y);
  put_f32(p + 24, z);
  put_u16(p + 28, command);
  put_u8(p + 30, target_system);
  put_u8(p + 31, target_component);
  put_u8(p + 32, frame);
  put_u8(p + 33, current);
  put_u8(p + 34, autocontinue);
}
CommandInt CommandInt::unpack(const std::uint8_t* p) {
  CommandInt m;
  m.param1 = get_f32(p + 0);
  m.param2 = get_f32(p + 4);
  m.param3 = get_f32(p + 8);
  m.param4 = get_f32(p + 12);
  m.x = get_i32(p + 16);
  m.y = get_i32(p + 20);
  m.z = get_f32(p + 24);
  m.command = get_u16(p + 28);
  m.target_system = get_u8(p + 30);
  m.target_component = get_u8(p + 31);
  m.frame = get_u8(p + 32);
  m.current = get_u8(p + 33);
  m.autocontinue = get_u8(p + 34);
  return m;
}

void CameraInformation::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_u32(p + 4, firmware_version);
  put_f32(p + 8, focal_length);
  put_f32(p + 12, sensor_size_h);
  put_f32(p + 16, sensor_size_v);
  put_u32(p + 20, flags);
  put_u16(p + 24, resolution_h);
  put_u16(p + 26, resolution_v);
  put_u16(p + 28, cam_definition_version);
  for (int i = 0; i < 32; ++i) put_u8(p + 30 + i, vendor_name[i]);
  for (int i = 0; i < 32; ++i) put_u8(p + 62 + i, model_name[i]);
  put_u8(p + 94, lens_id);
  put_chars(p + 95, cam_definition_uri, 140);
  put_u8(p + 235, gimbal_device_id);
  put_u8(p + 236, camera_device_id);
}
CameraInformation CameraInformation::unpack(const std::uint8_t* p) {
  CameraInformation m;
  m.time_boot_ms = get_u32(p + 0);
  m.firmware_version = get_u32(p + 4);
  m.focal_length = get_f32(p + 8);
  m.sensor_size_h = get_f32(p + 12);
  m.sensor_size_v = get_f32(p + 16);
  m.flags = get_u32(p + 20);
  m.resolution_h = get_u16(p + 24);
  m.resolution_v = get_u16(p + 26);
  m.cam_definition_version = get_u16(p + 28);
  for (int i = 0; i < 32; ++i) m.vendor_name[i] = get_u8(p + 30 + i);
  for (int i = 0; i < 32; ++i) m.model_name[i] = get_u8(p + 62 + i);
  m.lens_id = get_u8(p + 94);
  get_chars(p + 95, m.cam_definition_uri, 140);
  m.gimbal_device_id = get_u8(p + 235);
  m.camera_device_id = get_u8(p + 236);
  return m;
}

}  // namespace kestrel::hal::mavlink
