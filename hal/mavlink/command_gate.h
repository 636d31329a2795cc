// Who may command Kestrel: the one place every received command (COMMAND_LONG today, any
// command-like message added later) passes before it is obeyed. A command is
//  - not for us (ignored silently, not a refusal): addressed to another system, or to another
//    component of ours;
//  - refused (counted and logged by the caller, never acknowledged) when it came as MAVLink 1
//    (no signing possible), from a system id not on the allow-list, as a broadcast
//    (target_system 0) unless broadcasts are allowed, or unsigned while signing is required;
//  - accepted otherwise.
// Allow-list: CommandGateConfig::allowed_sysids; empty means the pinned autopilot's system id
// (commands forwarded on the vehicle) and 255 (the conventional ground station id).
// Pure, constant-size, no heap.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/mavlink/frame.h"

namespace kestrel::hal::mavlink {

enum class CommandVerdict : std::uint8_t {
  kAccept,
  kNotForUs,
  kRefuseMavlink1,
  kRefuseSender,
  kRefuseBroadcast,
  kRefuseUnsigned,
};
constexpr std::size_t kCommandVerdictCount = 6;

const char* to_string(CommandVerdict v);
inline bool refused(CommandVerdict v) { return v != CommandVerdict::kAccept && v != CommandVerdict::kNotForUs; }

struct CommandGateConfig {
  static constexpr std::size_t kMaxAllowed = 16;
  static constexpr std::uint8_t kDefaultGcsSysid = 255;
  std::array<std::uint8_t, kMaxAllowed> allowed_sysids{};
  std::size_t allowed_count = 0;  // 0: the pinned autopilot's system id and 255
  bool allow_broadcast = false;   // obey commands with target_system 0
  bool require_signed = false;    // refuse unsigned commands (set when signing is required)
};

// Identity the gate checks against: ours, and the autopilot we pinned (0: none yet).
struct CommandGateIds {
  std::uint8_t own_sysid = 0, own_compid = 0, autopilot_sysid = 0;
};

class CommandGate {
 public:
  explicit CommandGate(const CommandGateConfig& cfg) : cfg_(cfg) {}
  CommandVerdict check(const Frame& f, std::uint8_t target_system, std::uint8_t target_component,
                       const CommandGateIds& ids) const;
  bool sender_allowed(std::uint8_t sysid, std::uint8_t autopilot_sysid) const;

 private:
  CommandGateConfig cfg_;
};

}  // namespace kestrel::hal::mavlink
