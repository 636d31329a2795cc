// In-memory FcuLink pair for tests: bytes written by Kestrel land in to_fcu, bytes the test
// (playing the FCU) pushes into to_kestrel are read back. Fixed capacity, no heap in use.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>

#include "hal/interfaces/fcu_link.h"
#include "rtos_shim/containers/ring_buffer.h"

namespace kestrel::test {

class FakeLink final : public hal::FcuLink {
 public:
  static constexpr std::size_t kCap = 1 << 16;
  hal::LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override {
    n = 0;
    while (n < cap && to_kestrel.pop_into(buf[n]) == rt::Status::kOk) ++n;
    return hal::LinkStatus::kOk;
  }
  hal::LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override {
    n = 0;
    const std::size_t limit = write_limit < len ? write_limit : len;
    while (n < limit && to_fcu.push(buf[n]) == rt::Status::kOk) ++n;
    return n == 0 && len > 0 ? hal::LinkStatus::kWouldBlock : hal::LinkStatus::kOk;
  }
  void inject(const std::uint8_t* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) (void)to_kestrel.push(p[i]);
  }
  std::size_t take(std::uint8_t* out, std::size_t cap) {
    std::size_t n = 0;
    while (n < cap && to_fcu.pop_into(out[n]) == rt::Status::kOk) ++n;
    return n;
  }
  rt::RingBuffer<std::uint8_t, kCap> to_kestrel;
  rt::RingBuffer<std::uint8_t, kCap> to_fcu;
  std::size_t write_limit = kCap;  // bytes accepted per write() call
};

}  // namespace kestrel::test
