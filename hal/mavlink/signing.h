// MAVLink 2 message signing (mavlink.io "Message Signing"): a signed frame has incompat flag
// 0x01 and a 13-byte trailer: link id (1), timestamp (6, little-endian, 10 us units since
// 2015-01-01 00:00 GMT) and the first 6 bytes of
//   SHA-256(secret key (32) + header (10, from the magic byte) + payload + CRC + link id + timestamp).
// SigningContext verifies received frames and signs outgoing ones for one link:
//  - Verify: the signature must match; per stream (sysid, compid, link id) the timestamp must
//    grow; a new stream is accepted only if its timestamp is at most one minute behind the
//    local timestamp; the local timestamp follows the newest accepted one. kMaxStreams
//    streams are tracked; a new stream beyond that is refused.
//  - Sign: the local timestamp (never below the clock, +1 per frame so it is monotonic).
//  - require: unsigned frames are refused except RADIO_STATUS (the spec's exemption for radios
//    that cannot sign). HEARTBEAT is not exempt: it decides which autopilot Kestrel pins.
// Key file (load_signing_key, at init): a regular file with no group/other permissions (0600
// or 0400), holding 64 hex digits (the 32-byte key) or a passphrase whose SHA-256 is the key
// (the convention of MAVProxy's "signing setup", QGroundControl and node-mavlink).
// No heap in verify/sign; constant-size state.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "hal/mavlink/frame.h"

namespace kestrel::hal::mavlink {

constexpr std::uint32_t kMsgIdRadioStatus = 109;
// 2015-01-01 00:00:00 GMT as Unix time in microseconds.
constexpr std::int64_t kSigningEpochUnixUs = 1'420'070'400'000'000;
constexpr std::uint64_t kSigningTimestampMax = (std::uint64_t{1} << 48) - 1;

struct SigningKey {
  std::array<std::uint8_t, 32> bytes{};
  bool set = false;
};

struct SigningConfig {
  SigningKey key;            // key.set false: signing off (frames neither signed nor verified)
  std::uint8_t link_id = 0;  // link id written into outgoing signatures
  bool require = true;       // with a key: refuse unsigned frames (except RADIO_STATUS)
};

enum class SignatureCheck : std::uint8_t {
  kNotChecked,    // no key: signature trailer ignored
  kUnsignedOk,    // unsigned and allowed (not required, or exempt)
  kValid,         // signed, signature and timestamp good
  kUnsigned,      // unsigned while required: refuse
  kBadSignature,  // signature does not match the key
  kReplay,        // timestamp not newer than the stream's last (or a new stream too old)
  kTooManyStreams,
};

const char* to_string(SignatureCheck c);
inline bool accepted(SignatureCheck c) {
  return c == SignatureCheck::kNotChecked || c == SignatureCheck::kUnsignedOk || c == SignatureCheck::kValid;
}

// First 6 bytes of the signature of a v2 frame of `len_before_sig` bytes (header + payload +
// CRC) followed by link id and timestamp.
void compute_signature(const SigningKey& key, const std::uint8_t* frame, std::size_t len_before_sig,
                       std::uint8_t link_id, std::uint64_t timestamp, std::uint8_t out[6]);

class SigningContext {
 public:
  static constexpr std::size_t kMaxStreams = 16;
  static constexpr std::uint64_t kNewStreamWindow = 6'000'000;  // one minute in 10 us units

  explicit SigningContext(const SigningConfig& cfg) : cfg_(cfg) {}
  bool enabled() const { return cfg_.key.set; }
  bool required() const { return cfg_.key.set && cfg_.require; }

  // Raises the local timestamp to `now` (10 us units since the signing epoch) if it is behind.
  void observe_time(std::uint64_t now);
  std::uint64_t timestamp() const { return timestamp_; }

  // Checks a received frame (its raw bytes hold the trailer). Updates the stream on kValid.
  SignatureCheck verify(const Frame& f);
  // Signs the unsigned v2 frame of `len` bytes in `buf` in place: sets the signed flag,
  // recomputes the CRC, appends the 13-byte trailer. Returns the new length, 0 if it cannot
  // (not a v2 frame, unknown msgid, cap too small, timestamp exhausted).
  std::size_t sign(std::uint8_t* buf, std::size_t len, std::size_t cap);

 private:
  struct Stream {
    std::uint8_t sysid = 0, compid = 0, link_id = 0;
    bool used = false;
    std::uint64_t timestamp = 0;
  };
  SigningConfig cfg_;
  std::uint64_t timestamp_ = 0;
  std::array<Stream, kMaxStreams> streams_{};
};

// Reads a key file (see above). Returns false with a message naming the file and the problem.
bool load_signing_key(const std::string& path, SigningKey& out, std::string& err);

// Unix time in microseconds -> signing timestamp (10 us since 2015-01-01), clamped to 0..2^48-1.
std::uint64_t signing_timestamp_from_unix_us(std::int64_t unix_us);

}  // namespace kestrel::hal::mavlink
