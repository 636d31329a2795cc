// SHA-256 (FIPS 180-4), for MAVLink 2 message signing (signing.h). Incremental: update() any
// number of times, then final(). Constant-size state, no heap, no I/O.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

namespace kestrel::hal::mavlink {

class Sha256 {
 public:
  static constexpr std::size_t kDigestLen = 32;
  using Digest = std::array<std::uint8_t, kDigestLen>;

  Sha256() { reset(); }
  void reset();
  void update(const std::uint8_t* data, std::size_t n);
  Digest final();  // the digest; the object must be reset() before reuse

  static Digest of(const std::uint8_t* data, std::size_t n) {
    Sha256 h;
    h.update(data, n);
    return h.final();
  }

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_{};
  std::array<std::uint8_t, 64> buf_{};
  std::size_t buf_n_ = 0;
  std::uint64_t total_ = 0;  // bytes hashed
};

}  // namespace kestrel::hal::mavlink
