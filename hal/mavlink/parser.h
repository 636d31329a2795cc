// MAVLink byte-at-a-time parser: a pure state machine over a fixed 280-byte buffer (one frame
// of the largest kind: v2 header + 255 payload + CRC + 13-byte signature). Accepts MAVLink 2
// and MAVLink 1 frames of the messages in message_table.h; checks the CRC with CRC_EXTRA;
// zero-fills truncated payloads (a v2 length below the minimum is legal) to 255 bytes; keeps
// the signature trailer of signed frames in Frame::raw (verified by FcuProtocol's
// SigningContext); rejects unknown incompat flags and unknown message ids at the header.
// Resync: on any rejection the first buffered byte is dropped and the rest is re-scanned from
// the next magic byte, so a frame that starts inside a damaged one (line noise: a dropped or
// flipped byte) is still found. But a frame lying wholly inside a frame of an unknown message
// id (the extent its header gives) is not delivered (counted as nested): a COMMAND_LONG hidden
// in the payload of message 12000, which routers forward without being able to check it, is
// never executed, while the frame after a damaged one, which starts at or straddles its
// claimed end, still is. (Inside a bad-CRC frame of a known id the rescan does find frames:
// no router forwards such a frame, and line noise needs the recovery.) On a very noisy link
// a fake header found inside a damaged frame can hide the frames after it (counted as nested;
// the pty test measures it). Counts good / bad-CRC / unknown-msgid / bad-header frames and
// sequence gaps ("dropped") per source (up to kMaxSources sender ids). No heap, no I/O.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/mavlink/frame.h"

namespace kestrel::hal::mavlink {

struct ParserStats {
  std::uint32_t good = 0;           // frames delivered
  std::uint32_t bad_crc = 0;        // CRC mismatch
  std::uint32_t unknown_msgid = 0;  // header named a message Kestrel does not know
  std::uint32_t bad_header = 0;     // unknown incompat flags
  std::uint32_t dropped = 0;        // sequence-number gaps of known senders
  std::uint32_t garbage_bytes = 0;  // bytes skipped outside any frame candidate
  std::uint32_t nested = 0;         // complete frames found inside a rejected frame: dropped
};

class Parser {
 public:
  static constexpr std::size_t kMaxSources = 8;

  // Feeds one byte. True: a frame is complete; read it with frame() before the next call.
  bool push(std::uint8_t b);
  // After push() returned true, buffered bytes may hold further frames: call until false.
  bool poll();
  // Feeds n bytes, calling on_frame(const Frame&) for each frame.
  template <typename F>
  void parse(const std::uint8_t* data, std::size_t n, F&& on_frame) {
    for (std::size_t i = 0; i < n; ++i) {
      if (push(data[i])) {
        do {
          on_frame(frame_);
        } while (poll());
      }
    }
  }

  const Frame& frame() const { return frame_; }
  const ParserStats& stats() const { return stats_; }
  void reset_stats() { stats_ = ParserStats{}; }
  void reset();  // drops buffered bytes and sequence history

 private:
  enum class Step : std::uint8_t { kMore, kDone, kFail };
  Step consume(std::size_t i);
  bool run();
  void resync();
  void shadow(std::uint64_t end);
  void emit();
  void track_sequence();

  std::array<std::uint8_t, kMaxFrameLen> buf_{};
  std::size_t n_ = 0;    // bytes in buf_
  std::size_t pos_ = 0;  // bytes of buf_ consumed by the state machine
  std::uint64_t base_ = 0;        // stream offset of buf_[0]
  std::uint64_t shadow_end_ = 0;  // stream offset where the last rejected frame claims to end
  // header of the candidate in buf_
  std::size_t total_ = 0;
  const MessageInfo* info_ = nullptr;
  Frame frame_{};
  ParserStats stats_{};
  struct Source {
    std::uint8_t sysid = 0, compid = 0, last_seq = 0;
    bool used = false;
  };
  std::array<Source, kMaxSources> sources_{};
};

}  // namespace kestrel::hal::mavlink
