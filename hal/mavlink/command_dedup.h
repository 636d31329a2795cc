// Retransmitted commands are acknowledged again, not executed again (MAVLink command protocol:
// a sender that saw no COMMAND_ACK resends the COMMAND_LONG with confirmation incremented).
// Remembers the last kSlots executed commands (sender, command id, params) with their result
// for kWindowNs; a COMMAND_LONG with confirmation > 0 that matches one is a retransmission.
// Header-only, fixed capacity, no heap.
#pragma once
#include <array>
#include <cstdint>
#include <cstring>

#include "hal/mavlink/messages.h"
#include "rtos_shim/clock/clock.h"

namespace kestrel::hal::mavlink {

class CommandDedup {
 public:
  static constexpr std::size_t kSlots = 8;
  static constexpr std::int64_t kWindowNs = 5 * rt::kNsPerS;

  // True (and `result` set) when `c` from (sysid, compid) repeats a command executed recently.
  bool retransmission(const CommandLong& c, std::uint8_t sysid, std::uint8_t compid, std::int64_t now,
                      std::uint8_t& result) const {
    if (c.confirmation == 0) return false;
    for (const Slot& s : slots_) {
      if (s.used && now - s.t_ns <= kWindowNs && same(s, c, sysid, compid)) {
        result = s.result;
        return true;
      }
    }
    return false;
  }
  void remember(const CommandLong& c, std::uint8_t sysid, std::uint8_t compid, std::int64_t now,
                std::uint8_t result) {
    Slot& s = slots_[next_];
    next_ = (next_ + 1) % kSlots;
    s.used = true;
    s.sysid = sysid;
    s.compid = compid;
    s.command = c.command;
    s.t_ns = now;
    s.result = result;
    const float p[7] = {c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7};
    std::memcpy(s.params, p, sizeof p);
  }

 private:
  struct Slot {
    bool used = false;
    std::uint8_t sysid = 0, compid = 0, result = 0;
    std::uint16_t command = 0;
    std::int64_t t_ns = 0;
    float params[7] = {};
  };
  static bool same(const Slot& s, const CommandLong& c, std::uint8_t sysid, std::uint8_t compid) {
    const float p[7] = {c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7};
    return s.sysid == sysid && s.compid == compid && s.command == c.command &&
           std::memcmp(s.params, p, sizeof p) == 0;  // bitwise: NaN params compare equal to themselves
  }
  std::array<Slot, kSlots> slots_{};
  std::size_t next_ = 0;
};

}  // namespace kestrel::hal::mavlink
