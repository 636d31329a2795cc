#include "hal/mavlink/frame.h"

#include "hal/mavlink/crc.h"

namespace kestrel::hal::mavlink {

std::size_t truncated_length(const std::uint8_t* payload, std::size_t max_len) {
  std::size_t n = max_len;
  while (n > 1 && payload[n - 1] == 0) --n;
  return n;
}

std::size_t encode_v2(std::uint32_t msgid, const std::uint8_t* payload, std::uint8_t sysid,
                      std::uint8_t compid, std::uint8_t seq, std::uint8_t* out, std::size_t out_cap) {
  const MessageInfo* info = find_message(msgid);
  if (info == nullptr || out == nullptr) return 0;
  const std::size_t len = truncated_length(payload, info->max_len);
  const std::size_t total = kHeaderLenV2 + len + kChecksumLen;
  if (total > out_cap) return 0;
  out[0] = kMagicV2;
  out[1] = static_cast<std::uint8_t>(len);
  out[2] = 0;  // incompat flags: unsigned
  out[3] = 0;  // compat flags
  out[4] = seq;
  out[5] = sysid;
  out[6] = compid;
  out[7] = static_cast<std::uint8_t>(msgid);
  out[8] = static_cast<std::uint8_t>(msgid >> 8);
  out[9] = static_cast<std::uint8_t>(msgid >> 16);
  for (std::size_t i = 0; i < len; ++i) out[kHeaderLenV2 + i] = payload[i];
  std::uint16_t crc = crc16_mcrf4xx(out + 1, kHeaderLenV2 - 1 + len);
  crc = crc_accumulate(info->crc_extra, crc);
  out[kHeaderLenV2 + len] = static_cast<std::uint8_t>(crc);
  out[kHeaderLenV2 + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  return total;
}

std::size_t encode_v1(std::uint32_t msgid, const std::uint8_t* payload, std::uint8_t sysid,
                      std::uint8_t compid, std::uint8_t seq, std::uint8_t* out, std::size_t out_cap) {
  const MessageInfo* info = find_message(msgid);
  if (info == nullptr || out == nullptr || msgid > 255) return 0;
  const std::size_t len = info->min_len;
  const std::size_t total = kHeaderLenV1 + len + kChecksumLen;
  if (total > out_cap) return 0;
  out[0] = kMagicV1;
  out[1] = static_cast<std::uint8_t>(len);
  out[2] = seq;
  out[3] = sysid;
  out[4] = compid;
  out[5] = static_cast<std::uint8_t>(msgid);
  for (std::size_t i = 0; i < len; ++i) out[kHeaderLenV1 + i] = payload[i];
  std::uint16_t crc = crc16_mcrf4xx(out + 1, kHeaderLenV1 - 1 + len);
  crc = crc_accumulate(info->crc_extra, crc);
  out[kHeaderLenV1 + len] = static_cast<std::uint8_t>(crc);
  out[kHeaderLenV1 + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  return total;
}

}  // namespace kestrel::hal::mavlink
