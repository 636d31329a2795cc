#include "hal/mavlink/signing.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "hal/mavlink/crc.h"
#include "hal/mavlink/sha256.h"

namespace kestrel::hal::mavlink {
namespace {

constexpr std::size_t kTsLen = 6;

std::uint64_t read_ts(const std::uint8_t* p) {
  std::uint64_t t = 0;
  for (std::size_t i = 0; i < kTsLen; ++i) t |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return t;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

const char* to_string(SignatureCheck c) {
  switch (c) {
    case SignatureCheck::kNotChecked: return "not checked";
    case SignatureCheck::kUnsignedOk: return "unsigned, allowed";
    case SignatureCheck::kValid: return "valid";
    case SignatureCheck::kUnsigned: return "unsigned";
    case SignatureCheck::kBadSignature: return "bad signature";
    case SignatureCheck::kReplay: return "old timestamp (replay)";
    case SignatureCheck::kTooManyStreams: return "too many signing streams";
  }
  return "?";
}

void compute_signature(const SigningKey& key, const std::uint8_t* frame, std::size_t len_before_sig,
                       std::uint8_t link_id, std::uint64_t timestamp, std::uint8_t out[6]) {
  Sha256 h;
  h.update(key.bytes.data(), key.bytes.size());
  h.update(frame, len_before_sig);
  std::uint8_t tail[1 + kTsLen];
  tail[0] = link_id;
  for (std::size_t i = 0; i < kTsLen; ++i) tail[1 + i] = static_cast<std::uint8_t>(timestamp >> (8 * i));
  h.update(tail, sizeof tail);
  const Sha256::Digest d = h.final();
  for (std::size_t i = 0; i < 6; ++i) out[i] = d[i];
}

std::uint64_t signing_timestamp_from_unix_us(std::int64_t unix_us) {
  if (unix_us <= kSigningEpochUnixUs) return 0;
  const std::uint64_t t = static_cast<std::uint64_t>(unix_us - kSigningEpochUnixUs) / 10;
  return t > kSigningTimestampMax ? kSigningTimestampMax : t;
}

void SigningContext::observe_time(std::uint64_t now) {
  if (now > kSigningTimestampMax) now = kSigningTimestampMax;
  if (now > timestamp_) timestamp_ = now;
}

SignatureCheck SigningContext::verify(const Frame& f) {
  if (!cfg_.key.set) return SignatureCheck::kNotChecked;
  if (!f.is_signed) {
    if (!cfg_.require || f.msgid == kMsgIdRadioStatus) return SignatureCheck::kUnsignedOk;
    return SignatureCheck::kUnsigned;
  }
  if (f.version != 2 || f.raw_len < kHeaderLenV2 + kChecksumLen + kSignatureLen) return SignatureCheck::kBadSignature;
  const std::size_t body = f.raw_len - kSignatureLen;
  const std::uint8_t* sig = f.raw.data() + body;
  const std::uint8_t link_id = sig[0];
  const std::uint64_t ts = read_ts(sig + 1);
  std::uint8_t want[6];
  compute_signature(cfg_.key, f.raw.data(), body, link_id, ts, want);
  std::uint8_t diff = 0;  // constant time over the 6 bytes
  for (std::size_t i = 0; i < 6; ++i) diff |= static_cast<std::uint8_t>(want[i] ^ sig[1 + kTsLen + i]);
  if (diff != 0) return SignatureCheck::kBadSignature;
  Stream* s = nullptr;
  Stream* free_slot = nullptr;
  for (Stream& st : streams_) {
    if (st.used && st.sysid == f.sysid && st.compid == f.compid && st.link_id == link_id) {
      s = &st;
      break;
    }
    if (!st.used && free_slot == nullptr) free_slot = &st;
  }
  if (s == nullptr) {
    if (ts + kNewStreamWindow < timestamp_) return SignatureCheck::kReplay;
    if (free_slot == nullptr) return SignatureCheck::kTooManyStreams;
    *free_slot = Stream{f.sysid, f.compid, link_id, true, ts};
  } else {
    if (ts <= s->timestamp) return SignatureCheck::kReplay;
    s->timestamp = ts;
  }
  if (ts > timestamp_) timestamp_ = ts;
  return SignatureCheck::kValid;
}

std::size_t SigningContext::sign(std::uint8_t* buf, std::size_t len, std::size_t cap) {
  if (!cfg_.key.set || buf == nullptr || len < kHeaderLenV2 + kChecksumLen || buf[0] != kMagicV2) return 0;
  if (len + kSignatureLen > cap || timestamp_ >= kSigningTimestampMax) return 0;
  const std::size_t plen = buf[1];
  if (kHeaderLenV2 + plen + kChecksumLen != len) return 0;
  const std::uint32_t msgid = static_cast<std::uint32_t>(buf[7]) | (static_cast<std::uint32_t>(buf[8]) << 8) |
                              (static_cast<std::uint32_t>(buf[9]) << 16);
  const MessageInfo* info = find_message(msgid);
  if (info == nullptr) return 0;
  buf[2] |= kIflagSigned;  // the CRC covers the flags
  std::uint16_t crc = crc16_mcrf4xx(buf + 1, kHeaderLenV2 - 1 + plen);
  crc = crc_accumulate(info->crc_extra, crc);
  buf[kHeaderLenV2 + plen] = static_cast<std::uint8_t>(crc);
  buf[kHeaderLenV2 + plen + 1] = static_cast<std::uint8_t>(crc >> 8);
  const std::uint64_t ts = timestamp_++;
  std::uint8_t* sig = buf + len;
  sig[0] = cfg_.link_id;
  for (std::size_t i = 0; i < kTsLen; ++i) sig[1 + i] = static_cast<std::uint8_t>(ts >> (8 * i));
  compute_signature(cfg_.key, buf, len, cfg_.link_id, ts, sig + 1 + kTsLen);
  return len + kSignatureLen;
}

bool load_signing_key(const std::string& path, SigningKey& out, std::string& err) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    err = "signing key " + path + ": " + std::strerror(errno);
    return false;
  }
  struct stat st{};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    err = "signing key " + path + ": not a regular file";
    return false;
  }
  if ((st.st_mode & 077) != 0) {
    ::close(fd);
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    err = "signing key " + path + ": permissions " + mode +
          " let others read it; it must be 0600 (chmod 600 " + path + ")";
    return false;
  }
  char text[1025];
  std::size_t n = 0;
  while (n < sizeof text - 1) {
    const ssize_t r = ::read(fd, text + n, sizeof text - 1 - n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    n += static_cast<std::size_t>(r);
  }
  ::close(fd);
  while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == '\r' || text[n - 1] == ' ' || text[n - 1] == '\t')) --n;
  if (n == 0 || n >= sizeof text - 1) {
    err = "signing key " + path + (n == 0 ? ": empty" : ": longer than 1024 bytes");
    return false;
  }
  bool hex = n == 64;
  for (std::size_t i = 0; hex && i < n; ++i) hex = hex_digit(text[i]) >= 0;
  if (hex) {
    for (std::size_t i = 0; i < 32; ++i) {
      out.bytes[i] = static_cast<std::uint8_t>(hex_digit(text[2 * i]) * 16 + hex_digit(text[2 * i + 1]));
    }
  } else {
    out.bytes = Sha256::of(reinterpret_cast<const std::uint8_t*>(text), n);
  }
  out.set = true;
  return true;
}

}  // namespace kestrel::hal::mavlink
