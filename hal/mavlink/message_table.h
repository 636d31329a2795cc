// The MAVLink message table Kestrel speaks (a subset of common.xml): msgid -> minimum payload
// length (base fields), maximum length (with extensions) and CRC_EXTRA. Sorted by msgid and
// searched by binary search; values cross-checked against node-mavlink's mappings by the
// interop test (tests/interop/). Adding a message: its struct with its field list in
// messages.h (the lengths come from there) and one row in message_table.cpp.
#pragma once
#include <cstddef>
#include <cstdint>

namespace kestrel::hal::mavlink {

struct MessageInfo {
  std::uint32_t msgid;
  std::uint8_t min_len;    // payload length of the base (non-extension) fields
  std::uint8_t max_len;    // with all extension fields
  std::uint8_t crc_extra;  // seed of the message definition, appended to the CRC
  const char* name;
};

// nullptr when Kestrel does not know the message.
const MessageInfo* find_message(std::uint32_t msgid);
// All rows, for tests and the interop helper.
std::size_t message_count();
const MessageInfo& message_at(std::size_t i);

}  // namespace kestrel::hal::mavlink
