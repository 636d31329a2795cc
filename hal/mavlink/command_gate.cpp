#include "hal/mavlink/command_gate.h"

namespace kestrel::hal::mavlink {

const char* to_string(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::kAccept: return "accepted";
    case CommandVerdict::kNotForUs: return "not for us";
    case CommandVerdict::kRefuseMavlink1: return "MAVLink 1";
    case CommandVerdict::kRefuseSender: return "sender not allowed";
    case CommandVerdict::kRefuseBroadcast: return "broadcast";
    case CommandVerdict::kRefuseUnsigned: return "unsigned";
  }
  return "?";
}

bool CommandGate::sender_allowed(std::uint8_t sysid, std::uint8_t autopilot_sysid) const {
  if (cfg_.allowed_count == 0) {
    return sysid == CommandGateConfig::kDefaultGcsSysid || (autopilot_sysid != 0 && sysid == autopilot_sysid);
  }
  const std::size_t n = cfg_.allowed_count < cfg_.allowed_sysids.size() ? cfg_.allowed_count : cfg_.allowed_sysids.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (cfg_.allowed_sysids[i] == sysid) return true;
  }
  return false;
}

CommandVerdict CommandGate::check(const Frame& f, std::uint8_t target_system, std::uint8_t target_component,
                                  const CommandGateIds& ids) const {
  if (ids.own_sysid == 0) return CommandVerdict::kNotForUs;  // no identity yet
  if (target_system != ids.own_sysid && target_system != 0) return CommandVerdict::kNotForUs;
  if (target_component != ids.own_compid && target_component != 0) return CommandVerdict::kNotForUs;
  if (f.version != 2) return CommandVerdict::kRefuseMavlink1;
  if (!sender_allowed(f.sysid, ids.autopilot_sysid)) return CommandVerdict::kRefuseSender;
  if (target_system == 0 && !cfg_.allow_broadcast) return CommandVerdict::kRefuseBroadcast;
  if (cfg_.require_signed && !f.is_signed) return CommandVerdict::kRefuseUnsigned;
  return CommandVerdict::kAccept;
}

}  // namespace kestrel::hal::mavlink
