#include "hal/mavlink/messages.h"

#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {
using namespace wire;

void Heartbeat::pack(std::uint8_t* p) const {
  put_u32(p + 0, custom_mode);
  put_u8(p + 4, type);
  put_u8(p + 5, autopilot);
  put_u8(p + 6, base_mode);
  put_u8(p + 7, system_status);
  put_u8(p + 8, mavlink_version);
}
Heartbeat Heartbeat::unpack(const std::uint8_t* p) {
  Heartbeat m;
  m.custom_mode = get_u32(p + 0);
  m.type = get_u8(p + 4);
  m.autopilot = get_u8(p + 5);
  m.base_mode = get_u8(p + 6);
  m.system_status = get_u8(p + 7);
  m.mavlink_version = get_u8(p + 8);
  return m;
}

void SetMode::pack(std::uint8_t* p) const {
  put_u32(p + 0, custom_mode);
  put_u8(p + 4, target_system);
  put_u8(p + 5, base_mode);
}
SetMode SetMode::unpack(const std::uint8_t* p) {
  SetMode m;
  m.custom_mode = get_u32(p + 0);
  m.target_system = get_u8(p + 4);
  m.base_mode = get_u8(p + 5);
  return m;
}

void AttitudeMsg::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_f32(p + 4, roll);
  put_f32(p + 8, pitch);
  put_f32(p + 12, yaw);
  put_f32(p + 16, rollspeed);
  put_f32(p + 20, pitchspeed);
  put_f32(p + 24, yawspeed);
}
AttitudeMsg AttitudeMsg::unpack(const std::uint8_t* p) {
  AttitudeMsg m;
  m.time_boot_ms = get_u32(p + 0);
  m.roll = get_f32(p + 4);
  m.pitch = get_f32(p + 8);
  m.yaw = get_f32(p + 12);
  m.rollspeed = get_f32(p + 16);
  m.pitchspeed = get_f32(p + 20);
  m.yawspeed = get_f32(p + 24);
  return m;
}

void AttitudeQuaternion::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_f32(p + 4, q1);
  put_f32(p + 8, q2);
  put_f32(p + 12, q3);
  put_f32(p + 16, q4);
  put_f32(p + 20, rollspeed);
  put_f32(p + 24, pitchspeed);
  put_f32(p + 28, yawspeed);
  for (int i = 0; i < 4; ++i) put_f32(p + 32 + 4 * i, repr_offset_q[i]);
}
AttitudeQuaternion AttitudeQuaternion::unpack(const std::uint8_t* p) {
  AttitudeQuaternion m;
  m.time_boot_ms = get_u32(p + 0);
  m.q1 = get_f32(p + 4);
  m.q2 = get_f32(p + 8);
  m.q3 = get_f32(p + 12);
  m.q4 = get_f32(p + 16);
  m.rollspeed = get_f32(p + 20);
  m.pitchspeed = get_f32(p + 24);
  m.yawspeed = get_f32(p + 28);
  for (int i = 0; i < 4; ++i) m.repr_offset_q[i] = get_f32(p + 32 + 4 * i);
  return m;
}

void LocalPositionNed::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_f32(p + 4, x);
  put_f32(p + 8, y);
  put_f32(p + 12, z);
  put_f32(p + 16, vx);
  put_f32(p + 20, vy);
  put_f32(p + 24, vz);
}
LocalPositionNed LocalPositionNed::unpack(const std::uint8_t* p) {
  LocalPositionNed m;
  m.time_boot_ms = get_u32(p + 0);
  m.x = get_f32(p + 4);
  m.y = get_f32(p + 8);
  m.z = get_f32(p + 12);
  m.vx = get_f32(p + 16);
  m.vy = get_f32(p + 20);
  m.vz = get_f32(p + 24);
  return m;
}

void CommandLong::pack(std::uint8_t* p) const {
  put_f32(p + 0, param1);
  put_f32(p + 4, param2);
  put_f32(p + 8, param3);
  put_f32(p + 12, param4);
  put_f32(p + 16, param5);
  put_f32(p + 20, param6);
  put_f32(p + 24, param7);
  put_u16(p + 28, command);
  put_u8(p + 30, target_system);
  put_u8(p + 31, target_component);
  put_u8(p + 32, confirmation);
}
CommandLong CommandLong::unpack(const std::uint8_t* p) {
  CommandLong m;
  m.param1 = get_f32(p + 0);
  m.param2 = get_f32(p + 4);
  m.param3 = get_f32(p + 8);
  m.param4 = get_f32(p + 12);
  m.param5 = get_f32(p + 16);
  m.param6 = get_f32(p + 20);
  m.param7 = get_f32(p + 24);
  m.command = get_u16(p + 28);
  m.target_system = get_u8(p + 30);
  m.target_component = get_u8(p + 31);
  m.confirmation = get_u8(p + 32);
  return m;
}

void CommandAck::pack(std::uint8_t* p) const {
  put_u16(p + 0, command);
  put_u8(p + 2, result);
  put_u8(p + 3, progress);
  put_i32(p + 4, result_param2);
  put_u8(p + 8, target_system);
  put_u8(p + 9, target_component);
}
CommandAck CommandAck::unpack(const std::uint8_t* p) {
  CommandAck m;
  m.command = get_u16(p + 0);
  m.result = get_u8(p + 2);
  m.progress = get_u8(p + 3);
  m.result_param2 = get_i32(p + 4);
  m.target_system = get_u8(p + 8);
  m.target_component = get_u8(p + 9);
  return m;
}

namespace {
template <typename M>
void pack_target_floats(std::uint8_t* p, const M& m) {
  put_u32(p + 0, m.time_boot_ms);
  const float f[11] = {m.x, m.y, m.z, m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw, m.yaw_rate};
  for (int i = 0; i < 11; ++i) put_f32(p + 4 + 4 * i, f[i]);
  put_u16(p + 48, m.type_mask);
}
template <typename M>
void unpack_target_floats(const std::uint8_t* p, M& m) {
  m.time_boot_ms = get_u32(p + 0);
  float* f[11] = {&m.x, &m.y, &m.z, &m.vx, &m.vy, &m.vz, &m.afx, &m.afy, &m.afz, &m.yaw, &m.yaw_rate};
  for (int i = 0; i < 11; ++i) *f[i] = get_f32(p + 4 + 4 * i);
  m.type_mask = get_u16(p + 48);
}
}  // namespace

void SetPositionTargetLocalNed::pack(std::uint8_t* p) const {
  pack_target_floats(p, *this);
  put_u8(p + 50, target_system);
  put_u8(p + 51, target_component);
  put_u8(p + 52, coordinate_frame);
}
SetPositionTargetLocalNed SetPositionTargetLocalNed::unpack(const std::uint8_t* p) {
  SetPositionTargetLocalNed m;
  unpack_target_floats(p, m);
  m.target_system = get_u8(p + 50);
  m.target_component = get_u8(p + 51);
  m.coordinate_frame = get_u8(p + 52);
  return m;
}

void PositionTargetLocalNed::pack(std::uint8_t* p) const {
  pack_target_floats(p, *this);
  put_u8(p + 50, coordinate_frame);
}
PositionTargetLocalNed PositionTargetLocalNed::unpack(const std::uint8_t* p) {
  PositionTargetLocalNed m;
  unpack_target_floats(p, m);
  m.coordinate_frame = get_u8(p + 50);
  return m;
}

void HighresImu::pack(std::uint8_t* p) const {
  put_u64(p + 0, time_usec);
  const float f[13] = {xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag,
                       abs_pressure, diff_pressure, pressure_alt, temperature};
  for (int i = 0; i < 13; ++i) put_f32(p + 8 + 4 * i, f[i]);
  put_u16(p + 60, fields_updated);
  put_u8(p + 62, id);
}
HighresImu HighresImu::unpack(const std::uint8_t* p) {
  HighresImu m;
  m.time_usec = get_u64(p + 0);
  float* f[13] = {&m.xacc, &m.yacc, &m.zacc, &m.xgyro, &m.ygyro, &m.zgyro, &m.xmag,
                  &m.ymag, &m.zmag, &m.abs_pressure, &m.diff_pressure, &m.pressure_alt,
                  &m.temperature};
  for (int i = 0; i < 13; ++i) *f[i] = get_f32(p + 8 + 4 * i);
  m.fields_updated = get_u16(p + 60);
  m.id = get_u8(p + 62);
  return m;
}

void DistanceSensor::pack(std::uint8_t* p) const {
  put_u32(p + 0, time_boot_ms);
  put_u16(p + 4, min_distance);
  put_u16(p + 6, max_distance);
  put_u16(p + 8, current_distance);
  put_u8(p + 10, type);
  put_u8(p + 11, id);
  put_u8(p + 12, orientation);
  put_u8(p + 13, covariance);
  put_f32(p + 14, horizontal_fov);
  put_f32(p + 18, vertical_fov);
  for (int i = 0; i < 4; ++i) put_f32(p + 22 + 4 * i, quaternion[i]);
  put_u8(p + 38, signal_quality);
}
DistanceSensor DistanceSensor::unpack(const std::uint8_t* p) {
  DistanceSensor m;
  m.time_boot_ms = get_u32(p + 0);
  m.min_distance = get_u16(p + 4);
  m.max_distance = get_u16(p + 6);
  m.current_distance = get_u16(p + 8);
  m.type = get_u8(p + 10);
  m.id = get_u8(p + 11);
  m.orientation = get_u8(p + 12);
  m.covariance = get_u8(p + 13);
  m.horizontal_fov = get_f32(p + 14);
  m.vertical_fov = get_f32(p + 18);
  for (int i = 0; i < 4; ++i) m.quaternion[i] = get_f32(p + 22 + 4 * i);
  m.signal_quality = get_u8(p + 38);
  return m;
}

void ExtendedSysState::pack(std::uint8_t* p) const {
  put_u8(p + 0, vtol_state);
  put_u8(p + 1, landed_state);
}
ExtendedSysState ExtendedSysState::unpack(const std::uint8_t* p) {
  ExtendedSysState m;
  m.vtol_state = get_u8(p + 0);
  m.landed_state = get_u8(p + 1);
  return m;
}

void DebugVect::pack(std::uint8_t* p) const {
  put_u64(p + 0, time_usec);
  put_f32(p + 8, x);
  put_f32(p + 12, y);
  put_f32(p + 16, z);
  put_chars(p + 20, name, 10);
}
DebugVect DebugVect::unpack(const std::uint8_t* p) {
  DebugVect m;
  m.time_usec = get_u64(p + 0);
  m.x = get_f32(p + 8);
  m.y = get_f32(p + 12);
  m.z = get_f32(p + 16);
  get_chars(p + 20, m.name, 10);
  return m;
}

void StatusText::pack(std::uint8_t* p) const {
  put_u8(p + 0, severity);
  put_chars(p + 1, text, 50);
  put_u16(p + 51, id);
  put_u8(p + 53, chunk_seq);
}
StatusText StatusText::unpack(const std::uint8_t* p) {
  StatusText m;
  m.severity = get_u8(p + 0);
  get_chars(p + 1, m.text, 50);
  m.id = get_u16(p + 51);
  m.chunk_seq = get_u8(p + 53);
  return m;
}

void CameraTrackingImageStatus::pack(std::uint8_t* p) const {
  const float f[7] = {point_x, point_y, radius, rec_top_x, rec_top_y, rec_bottom_x, rec_bottom_y};
  for (int i = 0; i < 7; ++i) put_f32(p + 4 * i, f[i]);
  put_u8(p + 28, tracking_status);
  put_u8(p + 29, tracking_mode);
  put_u8(p + 30, target_data);
  put_u8(p + 31, camera_device_id);
}
CameraTrackingImageStatus CameraTrackingImageStatus::unpack(const std::uint8_t* p) {
  CameraTrackingImageStatus m;
  float* f[7] = {&m.point_x, &m.point_y, &m.radius, &m.rec_top_x, &m.rec_top_y, &m.rec_bottom_x,
                 &m.rec_bottom_y};
  for (int i = 0; i < 7; ++i) *f[i] = get_f32(p + 4 * i);
  m.tracking_status = get_u8(p + 28);
  m.tracking_mode = get_u8(p + 29);
  m.target_data = get_u8(p + 30);
  m.camera_device_id = get_u8(p + 31);
  return m;
}

}  // namespace kestrel::hal::mavlink
