// libFuzzer target: FcuProtocol's handling of decoded messages. The input is a script: each
// step picks a message type, sender, MAVLink version, a payload (the fuzzer's bytes) and how
// far virtual time advances; the frame is encoded with a valid CRC (so every step reaches the
// decoders, the pinning, the CommandGate and the command handlers) or, for one selector, the
// bytes go in raw. The first byte picks the configuration (pinned system id, allow-list,
// broadcast, signing with a key: then most frames are refused unsigned). Invariants after
// every step: valid telemetry is finite, a valid attitude is a unit quaternion stamped no later
// than its reception, the pinned autopilot never changes once set, commands never exceed the
// queue, and a finite setpoint is never refused as invalid.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hal/interfaces/fcu_link.h"
#include "hal/mavlink/fcu_protocol.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "rtos_shim/clock/clock.h"

using namespace kestrel;
using namespace kestrel::hal::mavlink;

namespace {

// Bytes for Kestrel to read; what it writes is discarded.
class ScriptLink final : public hal::FcuLink {
 public:
  std::uint8_t buf[4096];
  std::size_t n = 0, pos = 0;
  hal::LinkStatus read(std::uint8_t* out, std::size_t cap, std::size_t& got) override {
    got = n - pos < cap ? n - pos : cap;
    std::memcpy(out, buf + pos, got);
    pos += got;
    return hal::LinkStatus::kOk;
  }
  hal::LinkStatus write(const std::uint8_t*, std::size_t len, std::size_t& w) override {
    w = len;
    return hal::LinkStatus::kOk;
  }
  void put(const std::uint8_t* p, std::size_t k) {
    if (pos == n) pos = n = 0;
    if (n + k > sizeof buf) return;
    std::memcpy(buf + n, p, k);
    n += k;
  }
};

constexpr std::uint32_t kIds[] = {Heartbeat::kId,        AttitudeQuaternion::kId, HighresImu::kId,
                                  LocalPositionNed::kId, DistanceSensor::kId,     CommandLong::kId,
                                  CommandAck::kId,       StatusText::kId};
constexpr std::size_t kNumIds = sizeof kIds / sizeof kIds[0];

bool finite(const float* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

void check(const FcuProtocol& fcu, std::uint8_t& pinned) {
  const FcuAttitude& a = fcu.attitude();
  if (a.valid) {
    const float qn = a.q_nb[0] * a.q_nb[0] + a.q_nb[1] * a.q_nb[1] + a.q_nb[2] * a.q_nb[2] + a.q_nb[3] * a.q_nb[3];
    if (!finite(a.q_nb, 4) || std::fabs(qn - 1.0f) > 1e-3f || a.t_ns > a.rx_ns) __builtin_trap();
  }
  const FcuImu& imu = fcu.imu();
  if (imu.valid && (!finite(imu.accel_m_s2, 3) || !finite(imu.gyro_rad_s, 3) || imu.t_ns > imu.rx_ns)) __builtin_trap();
  const FcuLocalPosition& lp = fcu.local_position();
  if (lp.valid && (!finite(lp.pos_ned_m, 3) || !finite(lp.vel_ned_m_s, 3))) __builtin_trap();
  if (fcu.distance().valid && !std::isfinite(fcu.distance().distance_m)) __builtin_trap();
  if (pinned != 0 && fcu.pinned_sysid() != pinned) __builtin_trap();
  if (pinned == 0) pinned = fcu.pinned_sysid();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t mode = data[0];
  FcuConfig cfg;
  cfg.dry_run = (mode & 1) != 0;
  cfg.system_id = (mode & 2) ? 1 : 0;
  cfg.allow_mode_switch = cfg.allow_arm = true;
  if (mode & 4) {
    cfg.gate.allowed_sysids[0] = 42;
    cfg.gate.allowed_count = 1;
  }
  cfg.gate.allow_broadcast = (mode & 8) != 0;
  if (mode & 16) {
    for (std::size_t i = 0; i < cfg.signing.key.bytes.size(); ++i) cfg.signing.key.bytes[i] = static_cast<std::uint8_t>(i);
    cfg.signing.key.set = true;
    cfg.signing.require = (mode & 32) != 0;
  }
  rt::VirtualClock clock(1'000'000'000);
  ScriptLink link;
  FcuProtocol fcu(link, clock, cfg);
  std::uint8_t pinned = 0;
  std::uint8_t seq = 0;
  std::size_t i = 1;
  while (i + 4 <= size) {
    const std::uint8_t sel = data[i], sys = data[i + 1], comp = data[i + 2], len = data[i + 3];
    i += 4;
    const std::size_t take = len < size - i ? len : size - i;
    std::uint8_t payload[kMaxPayloadLen] = {};
    std::memcpy(payload, data + i, take < sizeof payload ? take : sizeof payload);
    i += take;
    std::uint8_t frame[kMaxFrameLen];
    std::size_t n = 0;
    const std::uint32_t id = kIds[sel % kNumIds];
    if ((sel >> 4) == 15) {
      link.put(payload, take);  // raw bytes
    } else if ((sel >> 4) == 14 && id < 256) {
      n = encode_v1(id, payload, sys, comp, seq++, frame, sizeof frame);
    } else {
      n = encode_v2(id, payload, sys, comp, seq++, frame, sizeof frame);
    }
    if (n > 0) link.put(frame, n);
    fcu.poll_rx();
    fcu.step_tx();
    GroundCommand g;
    std::size_t cmds = 0;
    while (fcu.pop_command(g)) {
      if (++cmds > FcuProtocol::kMaxCommands) __builtin_trap();
      if (g.type == GroundCommandType::kSelectAtPoint && !(g.x01 >= 0 && g.x01 <= 1 && g.y01 >= 0 && g.y01 <= 1)) __builtin_trap();
    }
    check(fcu, pinned);
    SetpointInput sp;
    sp.mode = SetpointMode::kVelocityYawRate;
    sp.vel_ned_m_s[0] = 1;
    if (fcu.send_setpoint(sp) == FcuStatus::kInvalid) __builtin_trap();
    clock.advance_ns(static_cast<std::int64_t>(sel & 0x0F) * 50 * rt::kNsPerMs);
  }
  return 0;
}
