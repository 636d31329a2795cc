// Little-endian field packing for MAVLink payloads, byte by byte (no struct casts, no
// alignment or host-endianness assumptions). Floats travel as their IEEE-754 bit pattern.
#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>

namespace kestrel::hal::mavlink::wire {

inline void put_u8(std::uint8_t* p, std::uint8_t v) { p[0] = v; }
inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_i32(std::uint8_t* p, std::int32_t v) { put_u32(p, static_cast<std::uint32_t>(v)); }
inline void put_i16(std::uint8_t* p, std::int16_t v) { put_u16(p, static_cast<std::uint16_t>(v)); }
inline void put_f32(std::uint8_t* p, float v) { put_u32(p, std::bit_cast<std::uint32_t>(v)); }
// Fixed-length char array: copies up to n bytes of the NUL-terminated s, zero-pads the rest.
inline void put_chars(std::uint8_t* p, const char* s, std::size_t n) {
  std::size_t i = 0;
  if (s != nullptr) {
    for (; i < n && s[i] != '\0'; ++i) p[i] = static_cast<std::uint8_t>(s[i]);
  }
  for (; i < n; ++i) p[i] = 0;
}

inline std::uint8_t get_u8(const std::uint8_t* p) { return p[0]; }
inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (static_cast<std::uint16_t>(p[1]) << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline std::int32_t get_i32(const std::uint8_t* p) { return static_cast<std::int32_t>(get_u32(p)); }
inline std::int16_t get_i16(const std::uint8_t* p) { return static_cast<std::int16_t>(get_u16(p)); }
inline float get_f32(const std::uint8_t* p) { return std::bit_cast<float>(get_u32(p)); }
// Copies n chars and NUL-terminates: `out` must hold n + 1.
inline void get_chars(const std::uint8_t* p, char* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<char>(p[i]);
  out[n] = '\0';
}

}  // namespace kestrel::hal::mavlink::wire
