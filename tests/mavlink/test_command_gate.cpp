// CommandGate, the single decision on who may command: addressing, MAVLink 1, allow-list
// (default: 255 and the pinned autopilot), broadcast, signing.
#include <catch2/catch.hpp>

#include <string>

#include "hal/mavlink/command_gate.h"

using namespace kestrel::hal::mavlink;

namespace {
Frame from(std::uint8_t sysid, int version = 2, bool is_signed = false) {
  Frame f;
  f.sysid = sysid;
  f.compid = 190;
  f.version = static_cast<std::uint8_t>(version);
  f.is_signed = is_signed;
  return f;
}
constexpr CommandGateIds kIds{1, 191, 1};
}  // namespace

TEST_CASE("CommandGate: defaults allow 255 and the pinned autopilot only", "[gate]") {
  const CommandGate g(CommandGateConfig{});
  REQUIRE(g.check(from(255), 1, 191, kIds) == CommandVerdict::kAccept);
  REQUIRE(g.check(from(1), 1, 0, kIds) == CommandVerdict::kAccept);
  REQUIRE(g.check(from(77), 1, 191, kIds) == CommandVerdict::kRefuseSender);
  REQUIRE(g.check(from(255), 0, 0, kIds) == CommandVerdict::kRefuseBroadcast);
  REQUIRE(g.check(from(255, 1), 1, 191, kIds) == CommandVerdict::kRefuseMavlink1);
  REQUIRE(g.check(from(77), 2, 191, kIds) == CommandVerdict::kNotForUs);
  REQUIRE(g.check(from(77), 1, 100, kIds) == CommandVerdict::kNotForUs);
  REQUIRE(g.check(from(255), 1, 191, CommandGateIds{0, 191, 0}) == CommandVerdict::kNotForUs);
  // No autopilot pinned yet: sysid 0 senders are not "the autopilot".
  REQUIRE(g.check(from(0), 1, 191, CommandGateIds{1, 191, 0}) == CommandVerdict::kRefuseSender);
  REQUIRE_FALSE(refused(CommandVerdict::kNotForUs));
  REQUIRE(refused(CommandVerdict::kRefuseSender));
}

TEST_CASE("CommandGate: an explicit list, broadcasts allowed, signatures required", "[gate]") {
  CommandGateConfig c;
  c.allowed_sysids[0] = 10;
  c.allowed_sysids[1] = 11;
  c.allowed_count = 2;
  c.allow_broadcast = true;
  c.require_signed = true;
  const CommandGate g(c);
  REQUIRE(g.check(from(10, 2, true), 0, 0, kIds) == CommandVerdict::kAccept);
  REQUIRE(g.check(from(11, 2, true), 1, 191, kIds) == CommandVerdict::kAccept);
  REQUIRE(g.check(from(255, 2, true), 1, 191, kIds) == CommandVerdict::kRefuseSender);
  REQUIRE(g.check(from(1, 2, true), 1, 191, kIds) == CommandVerdict::kRefuseSender);
  REQUIRE(g.check(from(10), 1, 191, kIds) == CommandVerdict::kRefuseUnsigned);
  REQUIRE(std::string(to_string(CommandVerdict::kRefuseBroadcast)) == "broadcast");
}
