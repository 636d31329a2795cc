// FcuLink: the non-blocking byte pipe to the flight controller (UART on Linux, an in-memory
// pipe to the simulated FCU, a recorded .tlog on replay). The MAVLink codec sits on top
// (hal/mavlink/). read() returns at once with whatever bytes are there; write() takes as many
// bytes as fit now and reports how many (the caller retries or drops the rest). No heap.
#pragma once
#include <cstddef>
#include <cstdint>

namespace kestrel::hal {

enum class LinkStatus : std::uint8_t {
  kOk = 0,      // n bytes moved (n may be 0 for read: nothing there)
  kWouldBlock,  // write: nothing could be written now
  kClosed,      // peer gone / end of recording
  kError,       // OS error
};

constexpr const char* to_string(LinkStatus s) {
  switch (s) {
    case LinkStatus::kOk: return "ok";
    case LinkStatus::kWouldBlock: return "would block";
    case LinkStatus::kClosed: return "closed";
    case LinkStatus::kError: return "error";
  }
  return "?";
}

class FcuLink {
 public:
  virtual ~FcuLink() = default;
  // Copies up to `cap` received bytes into buf; `n` = bytes copied.
  virtual LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) = 0;
  // Queues up to `len` bytes; `n` = bytes accepted.
  virtual LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) = 0;
};

}  // namespace kestrel::hal
