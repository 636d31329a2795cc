// GcsProtocol (Kestrel's camera component, parameters, the UDP ground-station link) against a
// scripted autopilot on one in-memory link and a scripted ground station on another: camera
// HEARTBEAT, CAMERA_INFORMATION on request (answered on the link asked), TRACK_RECTANGLE /
// TRACK_POINT / STOP_TRACKING as COMMAND_LONG and COMMAND_INT, retransmissions acknowledged but
// not executed twice, hostile parameters denied, the tracking status only while tracking at the
// requested interval, forwarding between the links, the parameter protocol, no allocation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "hal/mavlink/gcs_protocol.h"
#include "tests/mavlink/fake_link.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;

namespace {

struct TinyStore final : ParamStore {
  const char* names[2] = {"CTL_K1", "CTL_VEL_MAX"};
  float v[2] = {1.5f, 8.0f};
  float lo[2] = {0.0f, 0.5f}, hi[2] = {20.0f, 30.0f};
  std::size_t count() const override { return 2; }
  const char* name(std::size_t i) const override { return names[i]; }
  float value(std::size_t i) const override { return v[i]; }
  int find(const char* n) const override {
    for (int i = 0; i < 2; ++i)
      if (std::strcmp(n, names[i]) == 0) return i;
    return -1;
  }
  ParamSetStatus set(std::size_t i, float x) override {
    if (!(x >= lo[i] && x <= hi[i])) return ParamSetStatus::kOutOfRange;
    v[i] = x;
    return ParamSetStatus::kOk;
  }
};

struct Side {  // one link's far end: inject frames, collect what Kestrel wrote
  std::unique_ptr<test::FakeLink> link = std::make_unique<test::FakeLink>();
  LinkEncoder enc;
  Parser wire;
  std::vector<Frame> got;
  Side(std::uint8_t sys, std::uint8_t comp) : enc(sys, comp) {}
  template <typename M>
  void send(const M& m) {
    std::uint8_t b[kMaxFrameLen];
    link->inject(b, enc.encode(m, b, sizeof b));
  }
  std::vector<Frame> of(std::uint32_t msgid, int compid = -1) {
    std::uint8_t b[4096];
    std::size_t n;
    while ((n = link->take(b, sizeof b)) > 0) wire.parse(b, n, [&](const Frame& f) { got.push_back(f); });
    std::vector<Frame> out;
    for (const Frame& f : got)
      if (f.msgid == msgid && (compid < 0 || f.compid == compid)) out.push_back(f);
    return out;
  }
  void clear() {
    (void)of(0);
    got.clear();
  }
};

struct Rig {
  Side ap{1, 1};       // the autopilot on the FCU link (the GCS behind it uses sysid 255 too)
  Side gcs{255, 190};  // the ground station over "UDP"
  rt::VirtualClock clock{0};
  std::unique_ptr<FcuProtocol> fcu;
  std::unique_ptr<GcsProtocol> g;
  TinyStore store;
  ParamServer params{store};
  Rig() {
    FcuConfig fc;
    fc.dry_run = false;
    fcu = std::make_unique<FcuProtocol>(*ap.link, clock, fc);
    g = std::make_unique<GcsProtocol>(*fcu, clock, GcsConfig{}, gcs.link.get());
    g->set_param_server(&params);
    Heartbeat hb;
    hb.type = 2;
    hb.autopilot = kMavAutopilotPx4;
    ap.send(hb);
    step();
  }
  void step(int n = 1) {
    for (int i = 0; i < n; ++i) {
      fcu->poll_rx();
      g->poll_rx();
      g->step_tx();
      fcu->step_tx();
      g->flush_udp();
      clock.advance_ns(10 * rt::kNsPerMs);
    }
  }
};

CommandLong cmd(std::uint16_t id, float p1 = 0, float p2 = 0, float p3 = 0, float p4 = 0, std::uint8_t comp = 100) {
  CommandLong c;
  c.command = id;
  c.param1 = p1;
  c.param2 = p2;
  c.param3 = p3;
  c.param4 = p4;
  c.target_system = 1;
  c.target_component = comp;
  return c;
}

}  // namespace

TEST_CASE("camera component: HEARTBEAT as MAV_TYPE_CAMERA, CAMERA_INFORMATION where asked", "[gcs]") {
  Rig r;
  const auto hb = r.gcs.of(Heartbeat::kId, 100);
  REQUIRE(hb.size() == 1);
  REQUIRE(hb[0].as<Heartbeat>().type == kMavTypeCamera);
  REQUIRE(hb[0].sysid == 1);
  REQUIRE(r.ap.of(Heartbeat::kId, 100).size() == 1);  // also on the FCU link (forwarded by PX4/ArduPilot)
  r.gcs.send(cmd(kMavCmdRequestMessage, 259));
  r.ap.send(cmd(kMavCmdRequestCameraInformation, 1));
  r.step();
  const auto ig = r.gcs.of(CameraInformation::kId), ia = r.ap.of(CameraInformation::kId);
  REQUIRE(ig.size() == 1);
  REQUIRE(ia.size() == 1);
  const auto info = ig[0].as<CameraInformation>();
  REQUIRE((info.flags & kCameraCapFlagsHasTrackingPoint) != 0);
  REQUIRE((info.flags & kCameraCapFlagsHasTrackingRectangle) != 0);
  REQUIRE(info.resolution_h == 640);
  REQUIRE(std::string(reinterpret_cast<const char*>(info.vendor_name), 7) == "Kestrel");
  const auto acks = r.gcs.of(CommandAck::kId, 100);
  REQUIRE(acks.size() == 1);
  REQUIRE(acks[0].as<CommandAck>().result == kMavResultAccepted);
  REQUIRE(acks[0].as<CommandAck>().command == kMavCmdRequestMessage);
  REQUIRE(acks[0].as<CommandAck>().target_system == 255);
  // Other messages: unsupported, not silently dropped.
  r.gcs.clear();
  r.gcs.send(cmd(kMavCmdRequestMessage, 260));  // CAMERA_SETTINGS
  r.gcs.send(cmd(203, 1));                      // DO_DIGICAM_CONTROL
  r.step();
  const auto u = r.gcs.of(CommandAck::kId, 100);
  REQUIRE(u.size() == 2);
  REQUIRE(u[0].as<CommandAck>().result == kMavResultUnsupported);
  REQUIRE(u[1].as<CommandAck>().result == kMavResultUnsupported);
}

TEST_CASE("camera tracking commands: COMMAND_LONG and COMMAND_INT, retransmissions, hostile values", "[gcs]") {
  Rig r;
  CommandInt ci;
  ci.command = kMavCmdCameraTrackRectangle;
  ci.param1 = 0.6f;  // corners given bottom-right first
  ci.param2 = 0.7f;
  ci.param3 = 0.4f;
  ci.param4 = 0.5f;
  ci.target_system = 1;
  ci.target_component = 100;
  r.gcs.send(ci);
  CommandLong p = cmd(kMavCmdCameraTrackPoint, 0.25f, 0.75f);
  r.gcs.send(p);
  p.confirmation = 1;  // our ack "was lost": the GCS resends
  r.gcs.send(p);
  p.confirmation = 2;
  r.gcs.send(p);
  r.gcs.send(cmd(kMavCmdCameraTrackRectangle, std::nanf(""), 0, 1, 1));
  r.gcs.send(cmd(kMavCmdCameraTrackPoint, 1.5f, 0.5f));
  r.gcs.send(cmd(kMavCmdCameraStopTracking));
  r.gcs.send(cmd(kMavCmdCameraStopTracking, 0, 0, 0, 0, 101));  // another camera's
  r.step();
  GroundCommand g;
  REQUIRE(r.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kSelectInBox);
  REQUIRE(g.engage);
  REQUIRE(g.x01 == 0.4f);
  REQUIRE(g.y01 == 0.5f);
  REQUIRE(g.x1_01 == 0.6f);
  REQUIRE(g.y1_01 == 0.7f);
  REQUIRE(g.from_sysid == 255);
  REQUIRE(r.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kSelectAtPoint);
  REQUIRE(g.engage);
  REQUIRE(r.fcu->pop_command(g));  // the retransmissions were not executed: next is the stop
  REQUIRE(g.type == GroundCommandType::kStopFollow);
  REQUIRE_FALSE(r.fcu->pop_command(g));
  const auto acks = r.gcs.of(CommandAck::kId, 100);
  REQUIRE(acks.size() == 7);
  const std::uint8_t want[7] = {kMavResultAccepted, kMavResultAccepted, kMavResultAccepted, kMavResultAccepted,
                                kMavResultDenied, kMavResultDenied, kMavResultAccepted};
  for (std::size_t i = 0; i < 7; ++i) REQUIRE(acks[i].as<CommandAck>().result == want[i]);
  REQUIRE(r.g->stats().retransmissions == 2);
  // A new command with the same values (confirmation 0) is a new command.
  p.confirmation = 0;
  r.gcs.send(p);
  r.step();
  REQUIRE(r.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kSelectAtPoint);
}

TEST_CASE("CAMERA_TRACKING_IMAGE_STATUS only while tracking, at the interval asked for", "[gcs]") {
  Rig r;
  TargetImageStatus t;
  t.active = true;
  t.point_x = 0.5f;
  t.point_y = 0.4f;
  r.g->update_target(t);
  r.step(100);  // 1 s: not requested, not sent
  REQUIRE(r.gcs.of(CameraTrackingImageStatus::kId).empty());
  r.gcs.send(cmd(kMavCmdSetMessageInterval, 275, 50000));  // 20 Hz
  r.gcs.send(cmd(kMavCmdSetMessageInterval, 30, 50000));   // not the camera's to give
  r.step(100);
  const auto acks = r.gcs.of(CommandAck::kId, 100);
  REQUIRE(acks.size() == 2);
  REQUIRE(acks[0].as<CommandAck>().result == kMavResultAccepted);
  REQUIRE(acks[1].as<CommandAck>().result == kMavResultUnsupported);
  const auto st = r.gcs.of(CameraTrackingImageStatus::kId, 100);
  REQUIRE(st.size() >= 19);
  REQUIRE(st.size() <= 21);
  REQUIRE(st[0].as<CameraTrackingImageStatus>().tracking_status == kCameraTrackingStatusActive);
  REQUIRE(st[0].as<CameraTrackingImageStatus>().point_x == 0.5f);
  REQUIRE(r.ap.of(CameraTrackingImageStatus::kId).empty());  // asked over UDP: answered over UDP
  r.gcs.clear();
  r.g->update_target(TargetImageStatus{});
  r.step(100);
  const auto idle = r.gcs.of(CameraTrackingImageStatus::kId, 100);
  REQUIRE(idle.size() == 1);
  REQUIRE(idle[0].as<CameraTrackingImageStatus>().tracking_status == kCameraTrackingStatusIdle);
  r.gcs.send(cmd(kMavCmdSetMessageInterval, 275, -1));  // off
  r.g->update_target(t);
  r.step(50);
  REQUIRE(r.gcs.of(CameraTrackingImageStatus::kId, 100).size() == 1);
}

TEST_CASE("UDP link: FCU traffic forwarded to the GCS, GCS traffic to Kestrel checked or forwarded", "[gcs]") {
  Rig r;
  AttitudeQuaternion q;
  q.time_boot_ms = 5;
  r.ap.send(q);
  r.gcs.send(cmd(kMavCmdUser1, 0, 0, 0, 0, 191));       // to Kestrel's onboard component
  r.gcs.send(cmd(kMavCmdComponentArmDisarm, 1, 0, 0, 0, 1));  // to the autopilot
  r.step(2);
  REQUIRE(r.gcs.of(AttitudeQuaternion::kId, 1).size() == 1);
  REQUIRE_FALSE(r.gcs.of(Heartbeat::kId, 191).empty());  // Kestrel's own frames reach the GCS
  GroundCommand g;
  REQUIRE(r.fcu->pop_command(g));
  REQUIRE(g.type == GroundCommandType::kStartFollow);
  REQUIRE(r.gcs.of(CommandAck::kId, 191).size() == 1);
  bool forwarded = false;
  for (const Frame& f : r.ap.of(CommandLong::kId))
    if (f.sysid == 255 && f.as<CommandLong>().command == kMavCmdComponentArmDisarm) forwarded = true;
  REQUIRE(forwarded);
  // Setpoints stay on the FCU link.
  SetpointInput sp;
  sp.mode = SetpointMode::kVelocityYawRate;
  r.fcu->send_setpoint(sp);
  r.step();
  REQUIRE(r.gcs.of(SetPositionTargetLocalNed::kId).empty());
  REQUIRE(r.ap.of(SetPositionTargetLocalNed::kId).size() == 1);
}

TEST_CASE("parameter protocol at the camera component: list, read, set, refusal", "[gcs][param]") {
  Rig r;
  ParamRequestList l;
  l.target_system = 1;
  l.target_component = 0;  // QGroundControl asks every component
  r.gcs.send(l);
  r.step(3);
  const auto vals = r.gcs.of(ParamValue::kId, 100);
  REQUIRE(vals.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto v = vals[i].as<ParamValue>();
    REQUIRE(v.param_index == i);
    REQUIRE(v.param_count == 2);
    REQUIRE(v.param_type == kMavParamTypeReal32);
    REQUIRE(std::string(v.param_id) == r.store.names[i]);
  }
  r.gcs.clear();
  ParamSet s;
  s.target_system = 1;
  s.target_component = 100;
  std::strcpy(s.param_id, "CTL_K1");
  s.param_value = 2.5f;
  r.gcs.send(s);
  s.param_value = 1e9f;  // out of range: refused, the old value echoed
  r.gcs.send(s);
  std::strcpy(s.param_id, "NO_SUCH");
  r.gcs.send(s);
  ParamRequestRead rd;
  rd.target_system = 1;
  rd.target_component = 100;
  rd.param_index = 1;
  r.gcs.send(rd);
  r.step();
  const auto echo = r.gcs.of(ParamValue::kId, 100);
  REQUIRE(echo.size() == 3);
  REQUIRE(echo[0].as<ParamValue>().param_value == 2.5f);
  REQUIRE(echo[1].as<ParamValue>().param_value == 2.5f);
  REQUIRE(std::string(echo[2].as<ParamValue>().param_id) == "CTL_VEL_MAX");
  REQUIRE(r.store.v[0] == 2.5f);
  REQUIRE(r.g->stats().params_refused == 2);
  REQUIRE(r.gcs.of(StatusText::kId, 100).size() == 2);
}

TEST_CASE("GcsProtocol's steady state is allocation-free", "[gcs][alloc]") {
  Rig r;
  r.gcs.send(cmd(kMavCmdSetMessageInterval, 275, 0));
  r.step(10);
  TargetImageStatus t;
  t.active = true;
  r.g->update_target(t);
  std::uint64_t n = 0;
  {
    test::AllocGuard guard;
    for (int i = 0; i < 200; ++i) {
      AttitudeQuaternion q;
      r.ap.send(q);
      r.gcs.send(cmd(kMavCmdCameraTrackPoint, 0.5f, 0.5f));
      r.step();
      GroundCommand g;
      while (r.fcu->pop_command(g)) {
      }
      std::uint8_t b[4096];
      while (r.gcs.link->take(b, sizeof b) > 0) {
      }
      while (r.ap.link->take(b, sizeof b) > 0) {
      }
    }
    n = guard.count();
  }
  REQUIRE(n == 0);
}
