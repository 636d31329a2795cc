// FcuProtocol under hostile bytes (in-process, virtual time): out-of-range sample times,
// autopilot pinning against heartbeat hijack, a frame hidden in an unknown message's payload,
// who may command (allow-list, broadcast, MAVLink 1), refusals counted and recorded.
#include <catch2/catch.hpp>

#include <vector>

#include "hal/mavlink/fcu_protocol.h"
#include "tests/mavlink/fcu_fixture.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;
using test::cfg_with;
using test::Fixture;

namespace {

CommandLong user1(std::uint8_t target_system = 1, std::uint8_t target_component = 191) {
  CommandLong c;
  c.command = kMavCmdUser1;
  c.target_system = target_system;
  c.target_component = target_component;
  return c;
}

Heartbeat autopilot_hb(std::uint8_t autopilot) {
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = autopilot;
  return hb;
}

std::size_t acks(Fixture& fx) { return fx.sent_of(CommandAck::kId).size(); }

}  // namespace

TEST_CASE("HIGHRES_IMU with a time_usec the clock cannot hold is refused, not wrapped", "[fcu][security]") {
  Fixture fx(cfg_with(true));
  fx.fcu_heartbeat();
  HighresImu hi;
  hi.zacc = -9.8f;
  hi.time_usec = std::uint64_t{1} << 62;
  fx.from_fcu(hi);
  hi.time_usec = ~std::uint64_t{0};
  fx.from_fcu(hi);
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->imu().seq == 0);
  REQUIRE_FALSE(fx.fcu->imu().valid);
  REQUIRE(fx.fcu->stats().bad_times == 2);
  hi.time_usec = FcuProtocol::kMaxFcuTimeUs;  // the largest accepted
  fx.from_fcu(hi);
  hi.time_usec = FcuProtocol::kMaxFcuTimeUs + 1000;
  fx.from_fcu(hi);
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->imu().seq == 1);
  REQUIRE(fx.fcu->imu().valid);
  REQUIRE(fx.fcu->imu().t_ns <= fx.fcu->imu().rx_ns);
}

TEST_CASE("A generic heartbeat from another system id cannot hijack the FCU link", "[fcu][security]") {
  Fixture fx(cfg_with(true, 0));
  fx.from(42, 1, autopilot_hb(kMavAutopilotGeneric));  // the hijacker speaks first
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->system_id() == 0);
  REQUIRE(fx.fcu->stats().foreign_heartbeats == 1);
  for (int i = 0; i < 5; ++i) {
    fx.from(42, 1, autopilot_hb(kMavAutopilotGeneric));
    fx.fcu_heartbeat();  // the real PX4 on sysid 1
    fx.run_for(1 * rt::kNsPerS);
  }
  REQUIRE(fx.fcu->system_id() == 1);
  REQUIRE(fx.fcu->pinned_sysid() == 1);
  REQUIRE(fx.fcu->fcu_alive());
  REQUIRE(fx.fcu->stats().lost_events == 0);
}

TEST_CASE("Once pinned, no other system id or autopilot type is taken as the FCU", "[fcu][security]") {
  Fixture fx(cfg_with(true, 0));
  fx.fcu_heartbeat();  // PX4 on sysid 1: pinned
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->pinned_sysid() == 1);
  // A PX4 (and an ArduPilot) heartbeat from sysid 42 keeps coming; the real one stops.
  for (int i = 0; i < 50; ++i) {
    fx.from(42, 1, autopilot_hb(kMavAutopilotPx4));
    fx.from(42, 1, autopilot_hb(kMavAutopilotArdupilot));
    fx.run_for(100 * rt::kNsPerMs);
  }
  REQUIRE(fx.fcu->pinned_sysid() == 1);
  REQUIRE(fx.fcu->heartbeat().sysid == 1);
  REQUIRE(fx.fcu->link_state() == LinkState::kLost);  // the pinned FCU is gone; 42 does not replace it
  REQUIRE(fx.fcu->stats().foreign_heartbeats == 100);
  // Same system id, another autopilot type: not the pinned FCU either.
  fx.from(1, 1, autopilot_hb(kMavAutopilotArdupilot));
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->link_state() == LinkState::kLost);
  REQUIRE(fx.fcu->heartbeat().kind == AutopilotKind::kPx4);
  fx.fcu_heartbeat();
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->fcu_alive());
}

TEST_CASE("fcu.system_id pins the autopilot's system id", "[fcu][security]") {
  Fixture fx(cfg_with(true, 7));
  fx.fcu_heartbeat();  // PX4 on sysid 1: not ours
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->link_state() == LinkState::kNeverSeen);
  REQUIRE(fx.fcu->stats().foreign_heartbeats == 1);
  fx.from(7, 1, autopilot_hb(kMavAutopilotArdupilot));
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->fcu_alive());
  REQUIRE(fx.fcu->pinned_sysid() == 7);
  REQUIRE(fx.fcu->heartbeat().kind == AutopilotKind::kArduPilot);
}

TEST_CASE("A COMMAND_LONG inside an unknown message's payload is not executed", "[fcu][security]") {
  Fixture fx(cfg_with(true));
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  fx.sent.clear();
  fx.collect();
  fx.sent.clear();
  std::uint8_t inner[kMaxFrameLen];
  const std::size_t n = fx.gcs_enc.encode(user1(), inner, sizeof inner);
  std::vector<std::uint8_t> outer = {kMagicV2, static_cast<std::uint8_t>(n), 0, 0, 0, 255, 190, 0xE0, 0x2E, 0};
  outer.insert(outer.end(), inner, inner + n);  // msgid 12000 (0x2EE0)
  outer.push_back(0);
  outer.push_back(0);
  fx.link->inject(outer.data(), outer.size());
  fx.run_for(100 * rt::kNsPerMs);
  GroundCommand g;
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  REQUIRE(acks(fx) == 0);
  REQUIRE(fx.fcu->rx_stats().unknown_msgid == 1);
}

TEST_CASE("Commands are obeyed only from allowed senders, never as broadcast or MAVLink 1", "[fcu][security]") {
  Fixture fx(cfg_with(true, 0));
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->pinned_sysid() == 1);
  fx.sent.clear();
  fx.collect();
  fx.sent.clear();
  GroundCommand g;
  for (std::uint8_t sys : {77, 42, 66}) {
    fx.from(sys, 190, user1());
    fx.run_for(20 * rt::kNsPerMs);
    REQUIRE_FALSE(fx.fcu->pop_command(g));
  }
  REQUIRE(fx.fcu->stats().refused_by[static_cast<int>(CommandVerdict::kRefuseSender)] == 3);
  REQUIRE(fx.fcu->last_refusal().sysid == 66);
  REQUIRE(fx.fcu->last_refusal().command == kMavCmdUser1);
  REQUIRE(fx.fcu->last_refusal().verdict == CommandVerdict::kRefuseSender);
  fx.from(255, 190, user1(0, 0));  // broadcast from the ground station
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  REQUIRE(fx.fcu->stats().refused_by[static_cast<int>(CommandVerdict::kRefuseBroadcast)] == 1);
  fx.from(255, 190, user1(), 1);  // MAVLink 1
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  REQUIRE(fx.fcu->stats().refused_by[static_cast<int>(CommandVerdict::kRefuseMavlink1)] == 1);
  REQUIRE(fx.fcu->stats().commands_refused == 5);
  REQUIRE(acks(fx) == 0);  // refusals are not acknowledged
  // Addressed to another system: ignored, not a refusal.
  fx.from(77, 190, user1(9, 191));
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->stats().commands_refused == 5);
  // The default allow-list: 255 and the pinned autopilot's system.
  fx.from(255, 190, user1());
  fx.from(1, 2, user1());
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.from_sysid == 255);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.from_sysid == 1);
  REQUIRE(acks(fx) == 2);
}

TEST_CASE("gcs.allowed_sysids replaces the default list; broadcasts only when allowed", "[fcu][security]") {
  FcuConfig c = cfg_with(true);
  c.gate.allowed_sysids[0] = 200;
  c.gate.allowed_count = 1;
  c.gate.allow_broadcast = true;
  Fixture fx(c);
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  GroundCommand g;
  fx.from(255, 190, user1());
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  fx.from(200, 190, user1(0, 0));
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.from_sysid == 200);
  REQUIRE(fx.fcu->stats().commands_refused == 1);
}

TEST_CASE("Track ids in commands must be whole numbers: 2.5 is denied, not truncated", "[fcu][security]") {
  Fixture fx(cfg_with(true));
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  GroundCommand g;
  for (std::uint16_t cmd : {kMavCmdUser1, kMavCmdUser3}) {
    CommandLong c = user1();
    c.command = cmd;
    c.param1 = 2.5f;
    fx.from(255, 190, c);
    fx.run_for(20 * rt::kNsPerMs);
    REQUIRE_FALSE(fx.fcu->pop_command(g));
    c.param1 = 3.0f;
    fx.from(255, 190, c);
    fx.run_for(20 * rt::kNsPerMs);
    REQUIRE(fx.fcu->pop_command(g));
    REQUIRE(g.track_id == 3);
  }
  const auto a = fx.sent_of(CommandAck::kId);
  REQUIRE(a.size() == 4);
  REQUIRE(a[0].as<CommandAck>().result == kMavResultDenied);
  REQUIRE(a[1].as<CommandAck>().result == kMavResultAccepted);
  REQUIRE(a[2].as<CommandAck>().result == kMavResultDenied);
}
