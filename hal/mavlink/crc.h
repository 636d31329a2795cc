// CRC-16/MCRF4XX as MAVLink uses it (poly 0x1021 reflected, init 0xFFFF, no final xor; the
// "X.25" name in MAVLink sources is a misnomer: X-25 adds a final xor). Check value of
// "123456789" is 0x6F91. Byte-wise, no tables, no heap.
#pragma once
#include <cstddef>
#include <cstdint>

namespace kestrel::hal::mavlink {

constexpr std::uint16_t kCrcInit = 0xFFFF;

constexpr std::uint16_t crc_accumulate(std::uint8_t b, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(b ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (static_cast<std::uint16_t>(tmp) << 8) ^
                                    (static_cast<std::uint16_t>(tmp) << 3) ^ (tmp >> 4));
}

constexpr std::uint16_t crc_accumulate(const std::uint8_t* p, std::size_t n, std::uint16_t crc) {
  for (std::size_t i = 0; i < n; ++i) crc = crc_accumulate(p[i], crc);
  return crc;
}

constexpr std::uint16_t crc16_mcrf4xx(const std::uint8_t* p, std::size_t n) {
  return crc_accumulate(p, n, kCrcInit);
}

}  // namespace kestrel::hal::mavlink
