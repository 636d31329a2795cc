// MAVLink frame layout and the encoder. encode_v2() writes one MAVLink 2 frame: 10-byte header
// (0xFD, len, incompat 0, compat 0, seq, sysid, compid, msgid 24-bit LE), the payload with
// trailing zero bytes truncated (never below 1 byte: the first payload byte is always sent),
// and the CRC-16/MCRF4XX over header-after-magic + payload + CRC_EXTRA. Unsigned frames only.
// encode_v1() (MAVLink 1, msgid < 256, no truncation) exists for tests and old peers.
// Frame is what the parser delivers: payload zero-filled to 255 bytes, raw bytes kept for
// the .tlog recorder. Capacity: kMaxFrameLen = 280 bytes. No heap.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/mavlink/message_table.h"
#include "hal/mavlink/wire.h"

namespace kestrel::hal::mavlink {

constexpr std::uint8_t kMagicV1 = 0xFE;
constexpr std::uint8_t kMagicV2 = 0xFD;
constexpr std::uint8_t kIflagSigned = 0x01;
constexpr std::size_t kHeaderLenV1 = 6;
constexpr std::size_t kHeaderLenV2 = 10;
constexpr std::size_t kChecksumLen = 2;
constexpr std::size_t kSignatureLen = 13;
constexpr std::size_t kMaxPayloadLen = 255;
constexpr std::size_t kMaxFrameLen = kHeaderLenV2 + kMaxPayloadLen + kChecksumLen + kSignatureLen;  // 280
static_assert(kMaxFrameLen == 280);

struct Frame {
  std::uint8_t version = 2;  // 1 or 2
  std::uint8_t len = 0;      // payload length on the wire (after truncation)
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  bool is_signed = false;  // signature trailer present (skipped, not verified)
  std::array<std::uint8_t, kMaxPayloadLen> payload{};  // zero-filled past len
  std::array<std::uint8_t, kMaxFrameLen> raw{};        // the frame as received
  std::uint16_t raw_len = 0;

  template <typename M>
  M as() const {
    return unpack<M>(payload.data());
  }
};

// Payload length after dropping trailing zeros; at least 1 (the first byte is never dropped).
std::size_t truncated_length(const std::uint8_t* payload, std::size_t max_len);

// Writes one v2 frame for a payload of info->max_len bytes. Returns bytes written, 0 if the
// msgid is unknown or out_cap is too small.
std::size_t encode_v2(std::uint32_t msgid, const std::uint8_t* payload, std::uint8_t sysid,
                      std::uint8_t compid, std::uint8_t seq, std::uint8_t* out, std::size_t out_cap);
// MAVLink 1 frame with the base (min_len) payload; msgid must be < 256.
std::size_t encode_v1(std::uint32_t msgid, const std::uint8_t* payload, std::uint8_t sysid,
                      std::uint8_t compid, std::uint8_t seq, std::uint8_t* out, std::size_t out_cap);

template <typename M>
std::size_t encode(const M& m, std::uint8_t sysid, std::uint8_t compid, std::uint8_t seq,
                   std::uint8_t* out, std::size_t out_cap) {
  std::uint8_t p[kMaxPayloadLen] = {};
  pack(m, p);
  return encode_v2(M::kId, p, sysid, compid, seq, out, out_cap);
}

// One sending endpoint: own system/component id and its sequence number (wraps 255 -> 0).
class LinkEncoder {
 public:
  LinkEncoder(std::uint8_t sysid, std::uint8_t compid) : sysid_(sysid), compid_(compid) {}
  template <typename M>
  std::size_t encode(const M& m, std::uint8_t* out, std::size_t out_cap) {
    const std::size_t n = mavlink::encode(m, sysid_, compid_, seq_, out, out_cap);
    if (n != 0) ++seq_;
    return n;
  }
  std::uint8_t next_seq() const { return seq_; }
  std::uint8_t sysid() const { return sysid_; }
  std::uint8_t compid() const { return compid_; }
  void set_sysid(std::uint8_t s) { sysid_ = s; }

 private:
  std::uint8_t sysid_;
  std::uint8_t compid_;
  std::uint8_t seq_ = 0;
};

}  // namespace kestrel::hal::mavlink
