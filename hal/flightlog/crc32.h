// CRC-32 (IEEE 802.3 / zlib: reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF),
// slice-by-8 tables built at compile time. crc32("123456789") == 0xCBF43926. Incremental:
// crc32_update(crc32_update(kCrc32Init, a), b) then crc32_final() equals crc32(a ++ b).
// No heap, no state; safe from any thread.
#pragma once
#include <cstddef>
#include <cstdint>

namespace kestrel::hal {

constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;
std::uint32_t crc32_update(std::uint32_t state, const void* data, std::size_t n);
constexpr std::uint32_t crc32_final(std::uint32_t state) { return state ^ 0xFFFFFFFFu; }
inline std::uint32_t crc32(const void* data, std::size_t n) { return crc32_final(crc32_update(kCrc32Init, data, n)); }

}  // namespace kestrel::hal
