// FCU protocol against a scripted FCU on an in-memory link (virtual time): heartbeat rate and
// identity, system-id adoption, FCU loss and recovery, stream-interval requests with retry,
// setpoint encoding and dry_run, telemetry decoding and the HAL sensor adapters, ground
// commands and their acks, mode/arm gating, publishing, .tlog recording, no allocation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/fcu_sensors.h"
#include "tests/mavlink/fcu_fixture.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;

using test::Fixture;
using test::cfg_with;

TEST_CASE("Kestrel sends its onboard-computer HEARTBEAT at 1 Hz", "[fcu]") {
  Fixture fx(cfg_with(true));
  fx.run_for(10 * rt::kNsPerS);
  const auto hbs = fx.sent_of(Heartbeat::kId);
  REQUIRE(hbs.size() == 10);
  const auto hb = hbs[0].as<Heartbeat>();
  REQUIRE(hb.type == kMavTypeOnboardController);
  REQUIRE(hb.autopilot == kMavAutopilotInvalid);
  REQUIRE(hb.system_status == kMavStateActive);
  REQUIRE(hbs[0].sysid == 1);
  REQUIRE(hbs[0].compid == 191);
  REQUIRE(hbs[9].seq == static_cast<std::uint8_t>(hbs[0].seq + 9));  // nothing else sent
}

TEST_CASE("System id 0 adopts the autopilot's, never a GCS's", "[fcu]") {
  Fixture fx(cfg_with(true, 0));
  fx.run_for(2 * rt::kNsPerS);
  REQUIRE(fx.sent_of(Heartbeat::kId).empty());
  Heartbeat gcs;
  gcs.type = kMavTypeGcs;
  gcs.autopilot = kMavAutopilotInvalid;
  fx.from_gcs(gcs);
  fx.run_for(2 * rt::kNsPerS);
  REQUIRE(fx.sent_of(Heartbeat::kId).empty());
  fx.fcu_enc.set_sysid(42);
  fx.fcu_heartbeat();
  fx.run_for(2 * rt::kNsPerS);
  const auto hbs = fx.sent_of(Heartbeat::kId);
  REQUIRE(hbs.size() >= 2);
  REQUIRE(hbs.back().sysid == 42);
  REQUIRE(fx.fcu->system_id() == 42);
}

TEST_CASE("FCU loss after 3 s without heartbeat, recovery re-requests streams", "[fcu]") {
  Fixture fx(cfg_with(true));
  REQUIRE(fx.fcu->link_state() == LinkState::kNeverSeen);
  fx.fcu_heartbeat();
  fx.run_for(2900 * rt::kNsPerMs);
  REQUIRE(fx.fcu->link_state() == LinkState::kAlive);
  fx.run_for(200 * rt::kNsPerMs);
  REQUIRE(fx.fcu->link_state() == LinkState::kLost);
  REQUIRE(fx.fcu->stats().lost_events == 1);
  fx.run_for(5 * rt::kNsPerS);
  REQUIRE(fx.fcu->stats().lost_events == 1);  // reported once
  fx.sent.clear();
  fx.collect();
  fx.sent.clear();
  fx.fcu_heartbeat();
  fx.run_for(50 * rt::kNsPerMs);
  REQUIRE(fx.fcu->fcu_alive());
  const auto cmds = fx.sent_of(CommandLong::kId);
  REQUIRE_FALSE(cmds.empty());
  REQUIRE(cmds[0].as<CommandLong>().command == kMavCmdSetMessageInterval);
}

TEST_CASE("Stream intervals are requested one by one and retried until accepted", "[fcu]") {
  FcuConfig c = cfg_with(true);
  c.attitude_rate_hz = 50;
  c.imu_rate_hz = 100;
  c.local_position_rate_hz = 25;
  c.distance_rate_hz = 10;
  Fixture fx(c);
  fx.fcu_heartbeat();
  fx.run_for(2500 * rt::kNsPerMs);  // no ack: first request + 2 retries
  auto cmds = fx.sent_of(CommandLong::kId);
  REQUIRE(cmds.size() == 3);
  for (const Frame& f : cmds) {
    const auto cl = f.as<CommandLong>();
    REQUIRE(cl.command == 511);
    REQUIRE(cl.param1 == 31.0f);
    REQUIRE(cl.param2 == 20000.0f);
    REQUIRE(cl.target_system == 1);
    REQUIRE(cl.target_component == 1);
  }
  const float want_id[4] = {31, 105, 32, 132};
  const float want_us[4] = {20000, 10000, 40000, 100000};
  for (int k = 0; k < 4; ++k) {
    fx.sent.clear();
    fx.collect();
    fx.sent.clear();
    CommandAck a;
    a.command = 511;
    a.result = kMavResultAccepted;
    a.target_system = 1;
    a.target_component = 191;
    fx.from_fcu(a);
    fx.fcu_heartbeat();
    fx.run_for(20 * rt::kNsPerMs);
    cmds = fx.sent_of(CommandLong::kId);
    if (k < 3) {
      REQUIRE(cmds.size() == 1);
      REQUIRE(cmds[0].as<CommandLong>().param1 == want_id[k + 1]);
      REQUIRE(cmds[0].as<CommandLong>().param2 == want_us[k + 1]);
    } else {
      REQUIRE(cmds.empty());
    }
  }
  REQUIRE(fx.fcu->streams_configured());
  (void)want_us[0];
  (void)want_id[0];
}

TEST_CASE("Setpoints: dry_run sends nothing; accel and velocity type masks", "[fcu]") {
  SetpointInput acc;
  acc.mode = SetpointMode::kAcceleration;
  acc.accel_ned_m_s2[0] = 0.5f;
  acc.accel_ned_m_s2[1] = -0.25f;
  acc.accel_ned_m_s2[2] = 0.125f;
  {
    Fixture fx(cfg_with(true));
    fx.fcu_heartbeat();
    fx.run_for(100 * rt::kNsPerMs);
    REQUIRE(fx.fcu->send_setpoint(acc) == FcuStatus::kDryRun);
    fx.run_for(100 * rt::kNsPerMs);
    REQUIRE(fx.sent_of(SetPositionTargetLocalNed::kId).empty());
    REQUIRE(fx.fcu->stats().setpoints_dry_run == 1);
  }
  Fixture fx(cfg_with(false));
  REQUIRE(fx.fcu->send_setpoint(acc) == FcuStatus::kNotConnected);
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  REQUIRE(fx.fcu->send_setpoint(acc) == FcuStatus::kOk);
  SetpointInput vel;
  vel.mode = SetpointMode::kVelocityYawRate;
  vel.vel_ned_m_s[0] = 2;
  vel.vel_ned_m_s[1] = -1;
  vel.vel_ned_m_s[2] = 0.5f;
  vel.yaw_rate_rad_s = 0.3f;
  REQUIRE(fx.fcu->send_setpoint(vel) == FcuStatus::kOk);
  SetpointInput bad = vel;
  bad.vel_ned_m_s[1] = std::nanf("");
  REQUIRE(fx.fcu->send_setpoint(bad) == FcuStatus::kInvalid);
  REQUIRE(fx.fcu->send_setpoint(SetpointInput{}) == FcuStatus::kInvalid);
  const auto sp = fx.sent_of(SetPositionTargetLocalNed::kId);
  REQUIRE(sp.size() == 2);
  const auto a = sp[0].as<SetPositionTargetLocalNed>();
  REQUIRE(a.type_mask == 3135);
  REQUIRE(a.coordinate_frame == kMavFrameLocalNed);
  REQUIRE(a.afx == 0.5f);
  REQUIRE(a.afy == -0.25f);
  REQUIRE(a.afz == 0.125f);
  REQUIRE(a.target_system == 1);
  REQUIRE(a.target_component == 1);
  const auto v = sp[1].as<SetPositionTargetLocalNed>();
  REQUIRE(v.type_mask == 1479);
  REQUIRE(v.vx == 2.0f);
  REQUIRE(v.vy == -1.0f);
  REQUIRE(v.vz == 0.5f);
  REQUIRE(v.yaw_rate == 0.3f);
  REQUIRE(v.afx == 0.0f);
  // Acceleration + yaw rate (the follow law's accel output with its heading command).
  SetpointInput ayr = acc;
  ayr.mode = SetpointMode::kAccelerationYawRate;
  ayr.yaw_rate_rad_s = -0.2f;
  REQUIRE(fx.fcu->send_setpoint(ayr) == FcuStatus::kOk);
  ayr.yaw_rate_rad_s = std::nanf("");
  REQUIRE(fx.fcu->send_setpoint(ayr) == FcuStatus::kInvalid);
  const auto sp2 = fx.sent_of(SetPositionTargetLocalNed::kId);
  REQUIRE(sp2.size() == 3);
  const auto ay = sp2[2].as<SetPositionTargetLocalNed>();
  REQUIRE(ay.type_mask == 1087);
  REQUIRE(ay.afx == 0.5f);
  REQUIRE(ay.yaw_rate == -0.2f);
  REQUIRE(ay.vx == 0.0f);
}

TEST_CASE("Telemetry is decoded into plain structs and the HAL adapters", "[fcu]") {
  Fixture fx(cfg_with(true));
  FcuImuSource imu(*fx.fcu);
  FcuRangefinder rf(*fx.fcu);
  hal::ImuSample s;
  hal::RangeSample r;
  REQUIRE(imu.latest(s) == hal::SensorStatus::kNoData);
  REQUIRE(rf.latest(r) == hal::SensorStatus::kNoData);
  fx.fcu_heartbeat(kMavAutopilotPx4, 6u << 16, kMavModeFlagSafetyArmed | 1);
  AttitudeQuaternion q;
  q.time_boot_ms = 1000;
  q.q1 = 1.05f * std::cos(0.2f);  // slightly off unit: normalized on receipt
  q.q4 = 1.05f * std::sin(0.2f);
  q.yawspeed = 0.1f;
  fx.from_fcu(q);
  HighresImu hi;
  hi.zacc = -9.8f;
  hi.xgyro = 0.01f;
  fx.from_fcu(hi);
  LocalPositionNed lp;
  lp.z = -12.5f;
  lp.vx = 3;
  fx.from_fcu(lp);
  DistanceSensor ds;
  ds.min_distance = 10;
  ds.max_distance = 1200;
  ds.current_distance = 1250;  // out of range first
  ds.orientation = kMavSensorRotationPitch270;
  fx.from_fcu(ds);
  fx.clock.advance_ns(5 * rt::kNsPerMs);
  fx.fcu->poll_rx();
  REQUIRE(fx.fcu->heartbeat().armed);
  REQUIRE(fx.fcu->heartbeat().offboard);
  REQUIRE(fx.fcu->heartbeat().kind == AutopilotKind::kPx4);
  REQUIRE(imu.latest(s) == hal::SensorStatus::kOk);
  REQUIRE(s.attitude_valid);
  REQUIRE(s.q_nb[0] == Approx(std::cos(0.2f)));
  REQUIRE(s.q_nb[3] == Approx(std::sin(0.2f)));
  REQUIRE(s.rates_body_rad_s[2] == 0.1f);
  REQUIRE(s.accel_body_m_s2[2] == -9.8f);
  REQUIRE(s.t_ns == 5 * rt::kNsPerMs);
  REQUIRE(fx.fcu->local_position().pos_ned_m[2] == -12.5f);
  REQUIRE(fx.fcu->local_position().vel_ned_m_s[0] == 3.0f);
  REQUIRE(rf.latest(r) == hal::SensorStatus::kOk);
  REQUIRE_FALSE(r.valid);
  ds.current_distance = 345;
  fx.from_fcu(ds);
  // Telemetry from another system is ignored.
  LinkEncoder other(9, 1);
  std::uint8_t b[kMaxFrameLen];
  lp.z = -99;
  const std::size_t n = other.encode(lp, b, sizeof b);
  fx.link->inject(b, n);
  fx.fcu->poll_rx();
  REQUIRE(rf.latest(r) == hal::SensorStatus::kOk);
  REQUIRE(r.valid);
  REQUIRE(r.distance_m == Approx(3.45f));
  REQUIRE(r.min_m == Approx(0.1f));
  REQUIRE(fx.fcu->local_position().pos_ned_m[2] == -12.5f);
  // ArduPilot GUIDED is "offboard" too; STABILIZE is not (another vehicle: the autopilot
  // type is pinned with the first heartbeat).
  Fixture ap(cfg_with(true));
  ap.fcu_heartbeat(kMavAutopilotArdupilot, 4);
  ap.fcu->poll_rx();
  REQUIRE(ap.fcu->heartbeat().kind == AutopilotKind::kArduPilot);
  REQUIRE(ap.fcu->heartbeat().offboard);
  ap.fcu_heartbeat(kMavAutopilotArdupilot, 0);
  ap.fcu->poll_rx();
  REQUIRE_FALSE(ap.fcu->heartbeat().offboard);
}

TEST_CASE("Telemetry is stamped with the FCU's sample time, not the reading time", "[fcu][sync]") {
  for (const bool sync : {true, false}) {
    FcuConfig c = cfg_with(true);
    c.time_sync = sync;
    Fixture fx(c);
    fx.fcu_heartbeat();
    // FCU boot time 1000 ms is local time 3000 ms: samples are read 9 ms, then 2 ms, then 6 ms late.
    const std::int64_t boot0 = 3000 * rt::kNsPerMs;
    fx.clock.advance_ns(boot0);
    const std::uint32_t ms[] = {1000, 1020, 1040};
    const std::int64_t late[] = {9, 2, 6};
    for (int i = 0; i < 3; ++i) {
      AttitudeQuaternion q;
      q.q1 = 1;
      q.time_boot_ms = ms[i];
      const std::int64_t t_true = boot0 + (static_cast<std::int64_t>(ms[i]) - 1000) * rt::kNsPerMs;
      fx.clock.advance_ns(t_true + late[i] * rt::kNsPerMs - fx.clock.now_ns());
      fx.from_fcu(q);
      fx.fcu->poll_rx();
      const FcuAttitude& a = fx.fcu->attitude();
      REQUIRE(a.rx_ns == fx.clock.now_ns());
      if (!sync) {
        REQUIRE(a.t_ns == a.rx_ns);
      } else if (i == 0) {
        REQUIRE(a.t_ns == a.rx_ns);  // first sample: nothing better known
      } else {
        // The offset seen with the least delay (2 ms) holds, plus the drift allowance (24 ms
        // of elapsed time at kDriftPpm) for the third sample; the 6 ms of its reading do not count.
        REQUIRE(a.t_ns - t_true == 2 * rt::kNsPerMs + (i == 2 ? 24 * FcuClockSync::kDriftPpm : 0));
      }
    }
  }
}

TEST_CASE("Ground commands are queued and acknowledged", "[fcu]") {
  Fixture fx(cfg_with(true));
  fx.fcu_heartbeat();
  fx.run_for(20 * rt::kNsPerMs);
  fx.collect();
  fx.sent.clear();
  auto cmd = [&](std::uint16_t id, float p1, float p2 = 0, std::uint8_t comp = 191) {
    CommandLong c;
    c.command = id;
    c.param1 = p1;
    c.param2 = p2;
    c.target_system = 1;
    c.target_component = comp;
    fx.from_gcs(c);
  };
  cmd(kMavCmdUser1, 7);
  cmd(kMavCmdUser3, std::nanf(""));
  cmd(kMavCmdUser3, 12);
  cmd(kMavCmdCameraTrackPoint, 0.25f, 0.75f);
  cmd(kMavCmdUser2, 0);
  cmd(12345, 0);           // unknown, addressed to us
  cmd(kMavCmdUser1, 1, 0, 100);  // another component's
  fx.fcu->poll_rx();
  GroundCommand g;
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kStartFollow);
  REQUIRE(g.track_id == 7);
  REQUIRE(g.from_sysid == 255);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kSelectTrack);
  REQUIRE(g.track_id == 12);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kSelectAtPoint);
  REQUIRE(g.x01 == 0.25f);
  REQUIRE(g.y01 == 0.75f);
  REQUIRE(fx.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kStopFollow);
  REQUIRE_FALSE(fx.fcu->pop_command(g));
  const auto acks = fx.sent_of(CommandAck::kId);
  REQUIRE(acks.size() == 6);
  const std::uint8_t want[6] = {kMavResultAccepted, kMavResultDenied, kMavResultAccepted,
                                kMavResultAccepted, kMavResultAccepted, kMavResultUnsupported};
  for (int i = 0; i < 6; ++i) {
    const auto a = acks[static_cast<std::size_t>(i)].as<CommandAck>();
    REQUIRE(a.result == want[i]);
    REQUIRE(a.target_system == 255);
    REQUIRE(a.target_component == 190);
  }
  // Queue overflow -> temporarily rejected.
  for (std::size_t i = 0; i < FcuProtocol::kMaxCommands + 2; ++i) cmd(kMavCmdUser2, 0);
  fx.fcu->poll_rx();
  const auto acks2 = fx.sent_of(CommandAck::kId);
  REQUIRE(acks2.back().as<CommandAck>().result == kMavResultTemporarilyRejected);
}

TEST_CASE("Mode switch and arming only when the config allows it", "[fcu]") {
  {
    Fixture fx(cfg_with(false));
    fx.fcu_heartbeat();
    fx.run_for(20 * rt::kNsPerMs);
    REQUIRE(fx.fcu->request_offboard() == FcuStatus::kNotPermitted);
    REQUIRE(fx.fcu->request_arm(true) == FcuStatus::kNotPermitted);
    for (const Frame& f : fx.sent_of(CommandLong::kId)) {
      REQUIRE(f.as<CommandLong>().command == kMavCmdSetMessageInterval);
    }
  }
  FcuConfig c = cfg_with(false);
  c.allow_mode_switch = true;
  c.allow_arm = true;
  for (const auto ap : {kMavAutopilotPx4, kMavAutopilotArdupilot}) {
    Fixture fx(c);
    REQUIRE(fx.fcu->request_offboard() == FcuStatus::kNotConnected);
    fx.fcu_heartbeat(ap);
    fx.run_for(20 * rt::kNsPerMs);
    REQUIRE(fx.fcu->request_offboard() == FcuStatus::kOk);
    REQUIRE(fx.fcu->request_arm(true) == FcuStatus::kOk);
    std::vector<CommandLong> mine;
    for (const Frame& f : fx.sent_of(CommandLong::kId)) {
      const auto cl = f.as<CommandLong>();
      if (cl.command != kMavCmdSetMessageInterval) mine.push_back(cl);
    }
    REQUIRE(mine.size() == 2);
    REQUIRE(mine[0].command == kMavCmdDoSetMode);
    REQUIRE(mine[0].param1 == 1.0f);
    REQUIRE(mine[0].param2 == (ap == kMavAutopilotPx4 ? 6.0f : 4.0f));
    REQUIRE(mine[1].command == kMavCmdComponentArmDisarm);
    REQUIRE(mine[1].param1 == 1.0f);
    CommandAck a;
    a.command = kMavCmdDoSetMode;
    a.result = kMavResultAccepted;
    fx.from_fcu(a);
    fx.fcu->poll_rx();
    REQUIRE(fx.fcu->last_mode_ack() == kMavResultAccepted);
    REQUIRE(fx.fcu->last_arm_ack() == 255);
  }
}

TEST_CASE("Followed target and tracks are published", "[fcu]") {
  Fixture fx(cfg_with(true));
  TargetImageStatus t;
  t.active = true;
  t.point_x = 0.5f;
  t.point_y = 0.4f;
  t.radius = 0.05f;
  t.top_x = 0.45f;
  t.top_y = 0.35f;
  t.bottom_x = 0.55f;
  t.bottom_y = 0.45f;
  REQUIRE(fx.fcu->publish_target(t) == FcuStatus::kOk);
  REQUIRE(fx.fcu->publish_target(TargetImageStatus{}) == FcuStatus::kOk);
  REQUIRE(fx.fcu->publish_track_debug(17, 0.1f, -0.2f, 1.0f) == FcuStatus::kOk);
  const auto st = fx.sent_of(CameraTrackingImageStatus::kId);
  REQUIRE(st.size() == 2);
  const auto a = st[0].as<CameraTrackingImageStatus>();
  REQUIRE(a.tracking_status == kCameraTrackingStatusActive);
  REQUIRE(a.tracking_mode == kCameraTrackingModeRectangle);
  REQUIRE(a.point_x == 0.5f);
  REQUIRE(a.rec_bottom_y == 0.45f);
  const auto idle = st[1].as<CameraTrackingImageStatus>();
  REQUIRE(idle.tracking_status == kCameraTrackingStatusIdle);
  REQUIRE(std::isnan(idle.point_x));
  const auto dv = fx.sent_of(DebugVect::kId);
  REQUIRE(dv.size() == 1);
  REQUIRE(std::string(dv[0].as<DebugVect>().name) == "trk17");
  REQUIRE(dv[0].as<DebugVect>().y == -0.2f);
}

TEST_CASE("The link is recorded as .tlog with big-endian microsecond stamps", "[fcu][tlog]") {
  auto tlog = std::make_unique<TlogWriter>();
  auto link = std::make_unique<test::FakeLink>();
  rt::VirtualClock clock(1'234'567'000);  // 1234567 us
  FcuConfig c = cfg_with(true);
  c.tlog_offset_us = 1'000'000'000'000;  // 1e12 us
  FcuProtocol fcu(*link, clock, c, tlog.get());
  LinkEncoder ap(1, 1);
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = kMavAutopilotPx4;
  std::uint8_t b[kMaxFrameLen];
  const std::size_t n = ap.encode(hb, b, sizeof b);
  link->inject(b, n);
  fcu.poll_rx();
  fcu.step_tx();  // heartbeat + first stream request
  REQUIRE(tlog->frames() == 3);
  const std::uint64_t want = 1'000'000'000'000 + 1'234'567;
  for (int i = 0; i < 8; ++i) REQUIRE(tlog->data()[i] == static_cast<std::uint8_t>(want >> (56 - 8 * i)));
  TlogReader rd(tlog->data(), tlog->size());
  TlogRecord rec;
  std::vector<std::uint32_t> ids;
  Parser p;
  while (rd.next(rec) == rt::Status::kOk) {
    REQUIRE(rec.t_us == want);
    p.parse(rec.frame, rec.len, [&](const Frame& f) { ids.push_back(f.msgid); });
  }
  REQUIRE(ids == std::vector<std::uint32_t>{Heartbeat::kId, Heartbeat::kId, CommandLong::kId});
  REQUIRE(rd.offset() == tlog->size());
  // A corrupt byte stops the reader with a status, not a crash.
  std::vector<std::uint8_t> bad(tlog->data(), tlog->data() + tlog->size());
  bad[8] = 0x00;
  TlogReader rd2(bad.data(), bad.size());
  REQUIRE(rd2.next(rec) == rt::Status::kInvalidArgument);
  // Full buffer: frames are dropped and counted, never split.
  auto small = std::make_unique<TlogWriter>();
  std::size_t k = 0;
  while (small->append(k, b, n) == rt::Status::kOk) ++k;
  REQUIRE(small->dropped() == 1);
  REQUIRE(small->size() == k * (n + 8));
}

TEST_CASE("A short write keeps the rest of the frame queued", "[fcu]") {
  Fixture fx(cfg_with(true));
  fx.link->write_limit = 5;
  fx.run_for(2500 * rt::kNsPerMs);  // heartbeats at 0, 1, 2 s trickle out 5 bytes per step
  fx.link->write_limit = test::FakeLink::kCap;
  fx.run_for(20 * rt::kNsPerMs);
  REQUIRE(fx.sent_of(Heartbeat::kId).size() == 3);
  REQUIRE(fx.wire.stats().bad_crc == 0);
}

TEST_CASE("The FCU protocol's steady-state step is allocation-free", "[fcu][alloc]") {
  Fixture fx(cfg_with(false));
  fx.fcu_heartbeat();
  fx.run_for(100 * rt::kNsPerMs);
  SetpointInput sp;
  sp.mode = SetpointMode::kAcceleration;
  AttitudeQuaternion q;
  DistanceSensor ds;
  ds.current_distance = 300;
  ds.max_distance = 1000;
  CommandLong c;
  c.command = kMavCmdUser2;
  c.target_system = 1;
  c.target_component = 191;
  std::uint8_t sink[4096];
  GroundCommand g;
  kestrel::test::AllocGuard guard;
  for (int i = 0; i < 300; ++i) {
    fx.fcu_heartbeat();
    fx.from_fcu(q);
    fx.from_fcu(ds);
    if (i % 50 == 0) fx.from_gcs(c);
    fx.fcu->poll_rx();
    (void)fx.fcu->send_setpoint(sp);
    (void)fx.fcu->publish_target(TargetImageStatus{});
    (void)fx.fcu->publish_track_debug(static_cast<std::uint32_t>(i), 0, 0, 0);
    fx.fcu->step_tx();
    while (fx.fcu->pop_command(g)) {
    }
    fx.clock.advance_ns(10 * rt::kNsPerMs);
    (void)fx.link->take(sink, sizeof sink);
  }
  const auto allocs = guard.count();
  guard.disarm();
  REQUIRE(allocs == 0u);
  REQUIRE(fx.fcu->stats().setpoints_sent == 300);
  REQUIRE(fx.fcu->fcu_alive());
}
