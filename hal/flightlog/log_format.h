// Kestrel flight-log format, version 1 (little-endian throughout).
//
// A log is a sequence of files <dir>/<prefix>_<seq:06>.klog. Each file starts with a 32-byte
// file header and holds whole records:
//
//   file header: "KSTRLLOG"(8) version u16, header_bytes u16, file_seq u32, session_id u64,
//                reserved u32, crc32 of the preceding 28 bytes u32
//   record:      magic "KREC" u32 (0x4345524B), type u16, flags u16 (kRecordFlag*), payload_len u32,
//                t_ns i64 (loop clock when logged), payload_crc32 u32, header_crc32 u32 (of the
//                preceding 24 bytes), then payload_len bytes.
//
// Crash safety: the header CRC makes the length trustworthy before the payload is read, so a
// record cut by power loss (length beyond the end of the file, or a header cut short) is a
// torn tail, and a record with a bad payload CRC is skipped whole. A damaged header is skipped
// by scanning for the next magic with a valid header CRC. Nothing in a damaged file is fatal.
//
// Payloads of the HAL record types are fixed layouts written by the encode_* functions below;
// app outputs (tracks, selection, setpoints, ...) are opaque typed records (type >= kAppFirst).
// Capacity: payload_len <= kMaxPayloadBytes (a 1920x1080 I420 frame fits).
#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hal/interfaces/camera.h"
#include "hal/interfaces/imu.h"
#include "hal/interfaces/rangefinder.h"

namespace kestrel::hal::flightlog {

static_assert(std::endian::native == std::endian::little, "the flight log is written little-endian in place");

constexpr std::uint16_t kFormatVersion = 1;
constexpr char kFileMagic[8] = {'K', 'S', 'T', 'R', 'L', 'L', 'O', 'G'};
constexpr std::size_t kFileHeaderBytes = 32;
constexpr std::uint32_t kRecordMagic = 0x4345524Bu;  // "KREC" on disk
constexpr std::size_t kRecordHeaderBytes = 28;
// A copy of the session's configuration written at the start of a rotated file (not logged by
// the app at that point in time).
constexpr std::uint16_t kRecordFlagPreamble = 1;
constexpr std::uint32_t kMaxPayloadBytes = 4u << 20;  // 4 MiB

enum class RecordType : std::uint16_t {
  kSessionInfo = 1,   // opaque text (build id, config) written by the app at start
  kCameraInfo = 2,    // CameraInfoPayload
  kFrame = 3,         // FrameHeaderPayload + Y plane (tight) + chroma planes
  kCameraEvent = 4,   // CameraEventPayload: a grab() that returned no frame (status)
  kImu = 5,           // ImuPayload
  kRange = 6,         // RangePayload
  kFcuRx = 7,         // raw bytes read from the FCU link
  kFcuTx = 8,         // raw bytes written to the FCU link (accepted part)
  kFrameDecimated = 9,// FrameHeaderPayload only: a frame the app got but the log skipped
  kGcsRx = 10,        // raw bytes read from the ground-station link (gcs.udp)
  kGcsTx = 11,        // raw bytes written to the ground-station link (accepted part)
  kAppFirst = 0x100,  // app outputs: opaque typed records (see app/core for their layouts)
};

constexpr std::uint16_t to_u16(RecordType t) { return static_cast<std::uint16_t>(t); }

// --- little-endian helpers -------------------------------------------------------------
template <typename T>
inline void put(std::uint8_t*& p, T v) {
  std::memcpy(p, &v, sizeof(T));
  p += sizeof(T);
}
template <typename T>
inline T get(const std::uint8_t*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

// --- HAL payloads ------------------------------------------------------------------------
constexpr std::size_t kCameraInfoBytes = 16;
inline std::size_t encode_camera_info(const CameraInfo& c, std::uint8_t* out) {
  std::uint8_t* p = out;
  put<std::int32_t>(p, c.width);
  put<std::int32_t>(p, c.height);
  put<float>(p, c.fps);
  put<std::uint8_t>(p, static_cast<std::uint8_t>(c.chroma));
  put<std::uint8_t>(p, 0);
  put<std::uint16_t>(p, 0);
  return static_cast<std::size_t>(p - out);
}
inline bool decode_camera_info(const std::uint8_t* in, std::size_t n, CameraInfo& c) {
  if (n != kCameraInfoBytes) return false;
  const std::uint8_t* p = in;
  c.width = get<std::int32_t>(p);
  c.height = get<std::int32_t>(p);
  c.fps = get<float>(p);
  const std::uint8_t ch = get<std::uint8_t>(p);
  if (ch > static_cast<std::uint8_t>(ChromaLayout::kNv12)) return false;
  c.chroma = static_cast<ChromaLayout>(ch);
  return true;
}

struct FrameHeaderPayload {
  std::int32_t width = 0, height = 0;
  ChromaLayout chroma = ChromaLayout::kNone;
  std::uint64_t frame_counter = 0;
  std::int64_t t_ns = 0;  // capture time as the camera stamped it
};
constexpr std::size_t kFrameHeaderBytes = 28;
inline std::size_t encode_frame_header(const FrameHeaderPayload& f, std::uint8_t* out) {
  std::uint8_t* p = out;
  put<std::int32_t>(p, f.width);
  put<std::int32_t>(p, f.height);
  put<std::uint8_t>(p, static_cast<std::uint8_t>(f.chroma));
  put<std::uint8_t>(p, 0);
  put<std::uint16_t>(p, 0);
  put<std::uint64_t>(p, f.frame_counter);
  put<std::int64_t>(p, f.t_ns);
  return static_cast<std::size_t>(p - out);
}
// Plane bytes that follow the frame header for this geometry.
inline std::size_t frame_plane_bytes(std::int32_t w, std::int32_t h, ChromaLayout c) {
  return FrameBuffer::bytes_for(w, h, c);
}
inline bool decode_frame_header(const std::uint8_t* in, std::size_t n, FrameHeaderPayload& f) {
  if (n < kFrameHeaderBytes) return false;
  const std::uint8_t* p = in;
  f.width = get<std::int32_t>(p);
  f.height = get<std::int32_t>(p);
  const std::uint8_t ch = get<std::uint8_t>(p);
  p += 3;
  f.frame_counter = get<std::uint64_t>(p);
  f.t_ns = get<std::int64_t>(p);
  if (ch > static_cast<std::uint8_t>(ChromaLayout::kNv12)) return false;
  f.chroma = static_cast<ChromaLayout>(ch);
  return f.width > 0 && f.height > 0 && f.width <= 16384 && f.height <= 16384;
}

constexpr std::size_t kCameraEventBytes = 8;
struct CameraEventPayload {
  CameraStatus status = CameraStatus::kNoFrame;
};
inline std::size_t encode_camera_event(const CameraEventPayload& e, std::uint8_t* out) {
  std::uint8_t* p = out;
  put<std::uint8_t>(p, static_cast<std::uint8_t>(e.status));
  put<std::uint8_t>(p, 0);
  put<std::uint16_t>(p, 0);
  put<std::uint32_t>(p, 0);
  return static_cast<std::size_t>(p - out);
}
inline bool decode_camera_event(const std::uint8_t* in, std::size_t n, CameraEventPayload& e) {
  if (n != kCameraEventBytes || in[0] > static_cast<std::uint8_t>(CameraStatus::kError)) return false;
  e.status = static_cast<CameraStatus>(in[0]);
  return true;
}

constexpr std::size_t kImuBytes = 4 * 10 + 8 + 4 + 4;
inline std::size_t encode_imu(const ImuSample& s, std::uint8_t* out) {
  std::uint8_t* p = out;
  for (float v : s.q_nb) put<float>(p, v);
  for (float v : s.rates_body_rad_s) put<float>(p, v);
  for (float v : s.accel_body_m_s2) put<float>(p, v);
  put<std::int64_t>(p, s.t_ns);
  put<std::uint32_t>(p, s.seq);
  put<std::uint8_t>(p, s.attitude_valid ? 1 : 0);
  put<std::uint8_t>(p, s.rates_valid ? 1 : 0);
  put<std::uint8_t>(p, s.accel_valid ? 1 : 0);
  put<std::uint8_t>(p, 0);
  return static_cast<std::size_t>(p - out);
}
inline bool decode_imu(const std::uint8_t* in, std::size_t n, ImuSample& s) {
  if (n != kImuBytes) return false;
  const std::uint8_t* p = in;
  for (float& v : s.q_nb) v = get<float>(p);
  for (float& v : s.rates_body_rad_s) v = get<float>(p);
  for (float& v : s.accel_body_m_s2) v = get<float>(p);
  s.t_ns = get<std::int64_t>(p);
  s.seq = get<std::uint32_t>(p);
  s.attitude_valid = get<std::uint8_t>(p) != 0;
  s.rates_valid = get<std::uint8_t>(p) != 0;
  s.accel_valid = get<std::uint8_t>(p) != 0;
  return true;
}

constexpr std::size_t kRangeBytes = 4 * 3 + 8 + 4 + 4;
inline std::size_t encode_range(const RangeSample& s, std::uint8_t* out) {
  std::uint8_t* p = out;
  put<float>(p, s.distance_m);
  put<float>(p, s.min_m);
  put<float>(p, s.max_m);
  put<std::int64_t>(p, s.t_ns);
  put<std::uint32_t>(p, s.seq);
  put<std::uint8_t>(p, s.quality);
  put<std::uint8_t>(p, s.valid ? 1 : 0);
  put<std::uint16_t>(p, 0);
  return static_cast<std::size_t>(p - out);
}
inline bool decode_range(const std::uint8_t* in, std::size_t n, RangeSample& s) {
  if (n != kRangeBytes) return false;
  const std::uint8_t* p = in;
  s.distance_m = get<float>(p);
  s.min_m = get<float>(p);
  s.max_m = get<float>(p);
  s.t_ns = get<std::int64_t>(p);
  s.seq = get<std::uint32_t>(p);
  s.quality = get<std::uint8_t>(p);
  s.valid = get<std::uint8_t>(p) != 0;
  return true;
}

}  // namespace kestrel::hal::flightlog
