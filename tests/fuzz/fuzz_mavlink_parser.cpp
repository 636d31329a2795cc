// libFuzzer target: the MAVLink parser over arbitrary bytes. Invariants checked for every
// accepted frame: its size fits 280 bytes; decoding the payload as its message type and
// re-encoding it yields a frame the parser accepts again with the same (zero-filled) payload.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"

using namespace kestrel::hal::mavlink;

namespace {

template <typename M>
bool roundtrip_as(const Frame& f) {
  if (f.msgid != M::kId) return false;
  const M m = f.as<M>();
  std::uint8_t out[kMaxFrameLen];
  const std::size_t n = encode(m, f.sysid, f.compid, f.seq, out, sizeof out);
  if (n == 0 || n > kMaxFrameLen) __builtin_trap();
  Parser p;
  int frames = 0;
  p.parse(out, n, [&](const Frame& g) {
    ++frames;
    const MessageInfo* info = find_message(g.msgid);
    if (g.msgid != f.msgid || info == nullptr) __builtin_trap();
    // Char fields decode to NUL-terminated strings, so bytes after a NUL may differ: compare
    // the re-decoded struct by re-encoding once more (a fixed point after one round).
    const M m2 = g.as<M>();
    std::uint8_t out2[kMaxFrameLen];
    const std::size_t n2 = encode(m2, g.sysid, g.compid, g.seq, out2, sizeof out2);
    if (n2 != n || std::memcmp(out, out2, n) != 0) __builtin_trap();
  });
  if (frames != 1) __builtin_trap();
  return true;
}

template <typename... M>
void roundtrip(const Frame& f) {
  (roundtrip_as<M>(f) || ...);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Parser parser;
  std::uint32_t frames = 0;
  parser.parse(data, size, [&](const Frame& f) {
    ++frames;
    if (f.raw_len > kMaxFrameLen || f.raw_len < kHeaderLenV1 + kChecksumLen) __builtin_trap();
    if (find_message(f.msgid) == nullptr) __builtin_trap();
    roundtrip<Heartbeat, SetMode, AttitudeMsg, AttitudeQuaternion, LocalPositionNed, CommandLong,
              CommandAck, SetPositionTargetLocalNed, PositionTargetLocalNed, HighresImu,
              DistanceSensor, ExtendedSysState, DebugVect, StatusText, CameraTrackingImageStatus>(f);
  });
  if (parser.stats().good != frames) __builtin_trap();
  return 0;
}
