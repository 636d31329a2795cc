#include "hal/flightlog/crc32.h"

#include <array>
#include <cstring>

namespace kestrel::hal {

namespace {
struct Tables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  constexpr Tables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (std::size_t s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
  }
};
constexpr Tables kTables{};
}  // namespace

std::uint32_t crc32_update(std::uint32_t c, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  const auto& t = kTables.t;
  // Slice-by-8: two words per step (about twice the speed of slice-by-4; the recorder task
  // CRCs every byte it flushes, ~1 MB per run at 640x480 30 fps).
  while (n >= 8) {
    std::uint32_t w0, w1;
    std::memcpy(&w0, p, 4);  // little-endian host (static_assert in log_format.h)
    std::memcpy(&w1, p + 4, 4);
    c ^= w0;
    c = t[7][c & 0xFFu] ^ t[6][(c >> 8) & 0xFFu] ^ t[5][(c >> 16) & 0xFFu] ^ t[4][c >> 24] ^
        t[3][w1 & 0xFFu] ^ t[2][(w1 >> 8) & 0xFFu] ^ t[1][(w1 >> 16) & 0xFFu] ^ t[0][w1 >> 24];
    p += 8;
    n -= 8;
  }
  while (n >= 4) {
    std::uint32_t w;
    std::memcpy(&w, p, 4);  // little-endian host (static_assert in log_format.h)
    c ^= w;
    c = t[3][c & 0xFFu] ^ t[2][(c >> 8) & 0xFFu] ^ t[1][(c >> 16) & 0xFFu] ^ t[0][c >> 24];
    p += 4;
    n -= 4;
  }
  while (n--) c = (c >> 8) ^ t[0][(c ^ *p++) & 0xFFu];
  return c;
}

}  // namespace kestrel::hal
