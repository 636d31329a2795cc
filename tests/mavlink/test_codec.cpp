// MAVLink codec: CRC check value, golden frames, truncation, resync, rejection paths, v1,
// signed frames, sequence wrap and gap counting, allocation-free parsing.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "hal/mavlink/crc.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal::mavlink;

namespace {
std::string hex(const std::uint8_t* p, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", p[i]);
    s += b;
  }
  return s;
}
std::vector<Frame> parse_all(Parser& p, const std::vector<std::uint8_t>& bytes) {
  std::vector<Frame> out;
  p.parse(bytes.data(), bytes.size(), [&](const Frame& f) { out.push_back(f); });
  return out;
}
Heartbeat golden_heartbeat() {
  Heartbeat hb;
  hb.type = 18;
  hb.autopilot = 8;
  hb.base_mode = 0;
  hb.custom_mode = 0;
  hb.system_status = 4;
  hb.mavlink_version = 3;
  return hb;
}
std::vector<std::uint8_t> enc(const auto& m, std::uint8_t seq = 0, std::uint8_t sys = 1,
                              std::uint8_t comp = 191) {
  std::uint8_t buf[kMaxFrameLen];
  const std::size_t n = encode(m, sys, comp, seq, buf, sizeof buf);
  REQUIRE(n > 0);
  return {buf, buf + n};
}
}  // namespace

TEST_CASE("CRC-16/MCRF4XX check value", "[mavlink]") {
  const char* s = "123456789";
  REQUIRE(crc16_mcrf4xx(reinterpret_cast<const std::uint8_t*>(s), 9) == 0x6F91);
  // Not X-25 (which would add a final xor and give 0x906E).
  REQUIRE(static_cast<std::uint16_t>(crc16_mcrf4xx(reinterpret_cast<const std::uint8_t*>(s), 9) ^
                                     0xFFFF) == 0x906E);
}

TEST_CASE("HEARTBEAT golden frame from the MAVLink spec", "[mavlink]") {
  const auto f = enc(golden_heartbeat());
  REQUIRE(hex(f.data(), f.size()) == "fd0900000001bf000000000000001208000403aec6");
  Parser p;
  const auto got = parse_all(p, f);
  REQUIRE(got.size() == 1);
  const Heartbeat hb = got[0].as<Heartbeat>();
  REQUIRE(hb.type == 18);
  REQUIRE(hb.autopilot == 8);
  REQUIRE(hb.system_status == 4);
  REQUIRE(hb.mavlink_version == 3);
  REQUIRE(got[0].sysid == 1);
  REQUIRE(got[0].compid == 191);
}

TEST_CASE("Trailing zeros are truncated on send and zero-filled on receive", "[mavlink]") {
  CommandAck ack;  // extensions all zero -> 3 bytes, then result 0 too -> 2 bytes
  ack.command = 511;
  ack.result = 0;
  auto f = enc(ack);
  REQUIRE(f[1] == 2);  // command (2 bytes) kept, zero result truncated: below min_len 3
  Parser p;
  auto got = parse_all(p, f);
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].as<CommandAck>().command == 511);
  REQUIRE(got[0].as<CommandAck>().result == 0);

  // All-zero payload: the first byte is never truncated.
  Heartbeat zero;
  zero.mavlink_version = 0;
  f = enc(zero);
  REQUIRE(f[1] == 1);
  got = parse_all(p, f);
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].len == 1);

  // Extension fields survive a round trip; a zero in the middle stays.
  DistanceSensor ds;
  ds.current_distance = 1234;
  ds.signal_quality = 77;
  f = enc(ds);
  REQUIRE(f[1] == 39);
  got = parse_all(p, f);
  REQUIRE(got.size() == 1);
  const auto d = got[0].as<DistanceSensor>();
  REQUIRE(d.current_distance == 1234);
  REQUIRE(d.signal_quality == 77);
  REQUIRE(d.horizontal_fov == 0.0f);
}

TEST_CASE("The table's lengths, derived from the field lists, are common.xml's", "[mavlink]") {
  // msgid, base length, length with extensions: as MAVLink's own generator gives them.
  const std::uint16_t want[][3] = {
      {0, 9, 9},      {1, 31, 43},    {11, 6, 6},     {20, 20, 20},     {21, 2, 2},
      {22, 25, 25},   {23, 23, 23},   {30, 28, 28},   {31, 32, 48},     {32, 28, 28},
      {33, 28, 28},   {75, 35, 35},   {76, 33, 33},   {77, 3, 10},      {84, 53, 53},
      {85, 51, 51},   {105, 62, 63},  {132, 14, 39},  {245, 2, 2},      {250, 30, 30},
      {253, 51, 54},  {259, 235, 237}, {275, 31, 32}};
  REQUIRE(message_count() == std::size(want));
  for (const auto& w : want) {
    const MessageInfo* info = find_message(w[0]);
    REQUIRE(info != nullptr);
    CHECK(info->min_len == w[1]);
    CHECK(info->max_len == w[2]);
  }
}

TEST_CASE("Every message round-trips with random field values", "[mavlink]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  Parser p;
  SetPositionTargetLocalNed sp;
  sp.time_boot_ms = 123456;
  sp.afx = u(rng);
  sp.afy = u(rng);
  sp.afz = u(rng);
  sp.vx = u(rng);
  sp.yaw_rate = u(rng);
  sp.type_mask = kTypeMaskAccelOnly;
  sp.target_system = 1;
  sp.target_component = 1;
  sp.coordinate_frame = kMavFrameLocalNed;
  auto got = parse_all(p, enc(sp));
  REQUIRE(got.size() == 1);
  const auto s2 = got[0].as<SetPositionTargetLocalNed>();
  REQUIRE(s2.afx == sp.afx);
  REQUIRE(s2.afy == sp.afy);
  REQUIRE(s2.afz == sp.afz);
  REQUIRE(s2.vx == sp.vx);
  REQUIRE(s2.yaw_rate == sp.yaw_rate);
  REQUIRE(s2.type_mask == 3135);
  REQUIRE(s2.coordinate_frame == 1);

  HighresImu imu;
  imu.time_usec = 0x0123456789ABCDEFull;
  imu.zacc = -9.81f;
  imu.xgyro = u(rng);
  imu.fields_updated = 0xFFFF;
  imu.id = 3;
  got = parse_all(p, enc(imu));
  REQUIRE(got.size() == 1);
  const auto i2 = got[0].as<HighresImu>();
  REQUIRE(i2.time_usec == imu.time_usec);
  REQUIRE(i2.zacc == imu.zacc);
  REQUIRE(i2.xgyro == imu.xgyro);
  REQUIRE(i2.fields_updated == 0xFFFF);
  REQUIRE(i2.id == 3);

  StatusText st;
  st.severity = kMavSeverityInfo;
  std::snprintf(st.text, sizeof st.text, "kestrel up");
  got = parse_all(p, enc(st));
  REQUIRE(got.size() == 1);
  REQUIRE(std::string(got[0].as<StatusText>().text) == "kestrel up");

  CameraTrackingImageStatus cs;
  cs.point_x = std::nanf("");
  cs.rec_top_x = 0.25f;
  cs.rec_bottom_y = 0.75f;
  cs.tracking_status = kCameraTrackingStatusActive;
  cs.tracking_mode = kCameraTrackingModeRectangle;
  got = parse_all(p, enc(cs));
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].msgid == 275);
  const auto c2 = got[0].as<CameraTrackingImageStatus>();
  REQUIRE(std::isnan(c2.point_x));
  REQUIRE(c2.rec_top_x == 0.25f);
  REQUIRE(c2.rec_bottom_y == 0.75f);
  REQUIRE(c2.tracking_mode == 2);
  REQUIRE(p.stats().good == 4);
}

TEST_CASE("The parser resyncs after garbage and after a bad CRC", "[mavlink]") {
  std::vector<std::uint8_t> s = {0x00, 0xFD, 0xFD, 0x13, 0xFE, 0x42};
  const auto hb = enc(golden_heartbeat(), 0);
  s.insert(s.end(), hb.begin(), hb.end());
  auto bad = enc(golden_heartbeat(), 1);
  bad[12] ^= 0x10;  // payload bit flip
  s.insert(s.end(), bad.begin(), bad.end());
  // The garbage holds a plausible v1 header (0xFE, len 0x42) whose candidate spans the next
  // frames; they are only found once that candidate has failed, so more frames follow.
  for (int seq = 2; seq < 10; ++seq) {
    const auto hb2 = enc(golden_heartbeat(), static_cast<std::uint8_t>(seq));
    s.insert(s.end(), hb2.begin(), hb2.end());
  }
  Parser p;
  const auto got = parse_all(p, s);
  REQUIRE(got.size() == 9);
  REQUIRE(got[0].seq == 0);
  for (int k = 1; k < 9; ++k) REQUIRE(got[k].seq == k + 1);
  REQUIRE(p.stats().bad_crc >= 1);
  REQUIRE(p.stats().dropped == 1);  // seq 1 missing
}

TEST_CASE("A frame that begins inside a truncated one is still found", "[mavlink]") {
  auto a = enc(golden_heartbeat(), 0);
  a.resize(a.size() - 5);  // cut: its CRC will be computed over bytes of the next frame
  const auto b = enc(golden_heartbeat(), 1);
  std::vector<std::uint8_t> s = a;
  s.insert(s.end(), b.begin(), b.end());
  Parser p;
  const auto got = parse_all(p, s);
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].seq == 1);
}

TEST_CASE("Unknown msgid and unknown incompat flags are rejected", "[mavlink]") {
  auto f = enc(golden_heartbeat());
  Parser p;
  auto unk = f;
  unk[7] = 0x99;  // msgid 153: not in Kestrel's table
  REQUIRE(parse_all(p, unk).empty());
  REQUIRE(p.stats().unknown_msgid == 1);
  auto inc = f;
  inc[2] = 0x02;
  REQUIRE(parse_all(p, inc).empty());
  REQUIRE(p.stats().bad_header == 1);
  // the parser still works afterwards
  REQUIRE(parse_all(p, f).size() == 1);
}

TEST_CASE("A frame inside the payload of an unknown msgid is not delivered", "[mavlink]") {
  CommandLong c;
  c.command = kMavCmdUser1;
  c.target_system = 1;
  c.target_component = 191;
  const auto inner = enc(c, 7, 255, 190);
  // MAVLink 2 header of msgid 12000 carrying the COMMAND_LONG frame as its payload.
  std::vector<std::uint8_t> outer = {kMagicV2, static_cast<std::uint8_t>(inner.size()), 0, 0, 3, 66, 1,
                                     static_cast<std::uint8_t>(12000 & 0xFF),
                                     static_cast<std::uint8_t>((12000 >> 8) & 0xFF), 0};
  outer.insert(outer.end(), inner.begin(), inner.end());
  outer.push_back(0x12);  // CRC (unknown CRC_EXTRA: unverifiable)
  outer.push_back(0x34);
  const auto hb = enc(golden_heartbeat(), 1);
  outer.insert(outer.end(), hb.begin(), hb.end());
  Parser p;
  const auto got = parse_all(p, outer);
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].msgid == Heartbeat::kId);
  REQUIRE(p.stats().unknown_msgid == 1);
  // Fed one byte at a time: the same.
  Parser q;
  std::vector<Frame> one;
  for (std::uint8_t b : outer) q.parse(&b, 1, [&](const Frame& f) { one.push_back(f); });
  REQUIRE(one.size() == 1);
  REQUIRE(one[0].msgid == Heartbeat::kId);
}

TEST_CASE("After a damaged frame the next one is still delivered", "[mavlink]") {
  CommandLong c;
  c.command = kMavCmdUser1;
  c.target_system = 1;
  c.target_component = 191;
  std::vector<Frame> got;
  // Line noise: a flipped payload bit, a dropped payload byte, a flipped msgid bit (unknown
  // msgid, its payload is not rescanned): the next frame starts at or straddles the damaged
  // frame's claimed end, so it is not inside it and is delivered.
  for (int damage = 0; damage < 3; ++damage) {
    auto a = enc(c, 1);
    if (damage == 0) a[12] ^= 0x10;
    if (damage == 1) a.erase(a.begin() + 12);
    if (damage == 2) a[8] ^= 0x40;  // msgid 76 -> 16460: unknown
    auto b = enc(golden_heartbeat(), 2);
    a.insert(a.end(), b.begin(), b.end());
    Parser q;
    got = parse_all(q, a);
    INFO(damage);
    REQUIRE(got.size() == 1);
    REQUIRE(got[0].seq == 2);
  }
}

TEST_CASE("Sequence numbers wrap 255 -> 0 without counting drops", "[mavlink]") {
  LinkEncoder link(1, 191);
  Parser p;
  std::uint8_t buf[kMaxFrameLen];
  int frames = 0;
  for (int i = 0; i < 600; ++i) {
    const std::size_t n = link.encode(golden_heartbeat(), buf, sizeof buf);
    REQUIRE(buf[4] == static_cast<std::uint8_t>(i));
    p.parse(buf, n, [&](const Frame&) { ++frames; });
  }
  REQUIRE(frames == 600);
  REQUIRE(p.stats().dropped == 0);
  REQUIRE(link.next_seq() == static_cast<std::uint8_t>(600));
}

TEST_CASE("MAVLink 1 frames are accepted", "[mavlink]") {
  std::uint8_t pl[kMaxPayloadLen] = {};
  AttitudeMsg a;
  a.time_boot_ms = 42;
  a.roll = 0.5f;
  a.yawspeed = -1.25f;
  pack(a, pl);
  std::uint8_t buf[kMaxFrameLen];
  const std::size_t n = encode_v1(AttitudeMsg::kId, pl, 7, 1, 9, buf, sizeof buf);
  REQUIRE(n == 6 + 28 + 2);
  REQUIRE(buf[0] == 0xFE);
  Parser p;
  const auto got = parse_all(p, {buf, buf + n});
  REQUIRE(got.size() == 1);
  REQUIRE(got[0].version == 1);
  REQUIRE(got[0].sysid == 7);
  REQUIRE(got[0].seq == 9);
  REQUIRE(got[0].as<AttitudeMsg>().roll == 0.5f);
  REQUIRE(got[0].as<AttitudeMsg>().yawspeed == -1.25f);
}

TEST_CASE("Signed frames: the 13-byte signature is skipped", "[mavlink]") {
  auto f = enc(golden_heartbeat());
  // Mark signed and recompute the CRC (incompat flags are covered by it).
  f[2] = kIflagSigned;
  const std::size_t len = f[1];
  std::uint16_t crc = crc16_mcrf4xx(f.data() + 1, 9 + len);
  crc = crc_accumulate(std::uint8_t{50}, crc);
  f[10 + len] = static_cast<std::uint8_t>(crc);
  f[11 + len] = static_cast<std::uint8_t>(crc >> 8);
  for (int i = 0; i < 13; ++i) f.push_back(static_cast<std::uint8_t>(0xFD - i));  // tricky bytes
  const auto next = enc(golden_heartbeat(), 1);
  f.insert(f.end(), next.begin(), next.end());
  Parser p;
  const auto got = parse_all(p, f);
  REQUIRE(got.size() == 2);
  REQUIRE(got[0].is_signed);
  REQUIRE(got[0].raw_len == 10 + len + 2 + 13);
  REQUIRE_FALSE(got[1].is_signed);
  REQUIRE(p.stats().bad_crc == 0);
}

TEST_CASE("Parsing is allocation-free", "[mavlink][alloc]") {
  std::vector<std::uint8_t> s;
  for (int i = 0; i < 50; ++i) {
    const auto f = enc(golden_heartbeat(), static_cast<std::uint8_t>(i));
    s.insert(s.end(), f.begin(), f.end());
    s.push_back(0xFD);  // garbage in between
  }
  Parser p;
  int n = 0;
  REQUIRE_NO_ALLOC(p.parse(s.data(), s.size(), [&](const Frame&) { ++n; }));
  REQUIRE(n == 50);
  std::uint8_t buf[kMaxFrameLen];
  std::size_t len = 0;
  REQUIRE_NO_ALLOC(len = encode(golden_heartbeat(), 1, 191, 0, buf, sizeof buf));
  REQUIRE(len == 21);
}
