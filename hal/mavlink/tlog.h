// Telemetry log (.tlog, the MAVProxy/QGroundControl format): every MAVLink frame preceded by
// its time as a big-endian uint64 of microseconds (Unix epoch by convention; the writer takes
// whatever time base the caller passes). TlogWriter appends into a fixed in-memory buffer (no
// heap, no I/O in the loop) and flush() hands the bytes to a file descriptor from a
// low-priority task; a full buffer drops whole frames and counts them. TlogReader walks a
// .tlog held in memory record by record (frame length from the MAVLink header).
// Capacity: TlogWriter::kCapacity bytes between flushes.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "rtos_shim/containers/status.h"

namespace kestrel::hal::mavlink {

class TlogWriter {
 public:
  static constexpr std::size_t kCapacity = 64 * 1024;
  static constexpr std::size_t kStampLen = 8;

  // kFull: the frame (with its stamp) does not fit; nothing written, counted in dropped().
  rt::Status append(std::uint64_t t_us, const std::uint8_t* frame, std::size_t n);
  // Writes the pending bytes to fd (blocking write loop; EINTR retried). kIoError on failure
  // (pending bytes kept).
  rt::Status flush(int fd);
  const std::uint8_t* data() const { return buf_.data(); }
  std::size_t size() const { return n_; }
  void clear() { n_ = 0; }
  std::uint32_t frames() const { return frames_; }
  std::uint32_t dropped() const { return dropped_; }

 private:
  std::array<std::uint8_t, kCapacity> buf_{};
  std::size_t n_ = 0;
  std::uint32_t frames_ = 0;
  std::uint32_t dropped_ = 0;
};

struct TlogRecord {
  std::uint64_t t_us = 0;
  const std::uint8_t* frame = nullptr;
  std::size_t len = 0;
};

class TlogReader {
 public:
  TlogReader(const std::uint8_t* data, std::size_t n) : data_(data), n_(n) {}
  // kOk: `out` is the next record; kEmpty: end; kInvalidArgument: corrupt (bad magic or a
  // record running past the end) - reading stops there.
  rt::Status next(TlogRecord& out);
  std::size_t offset() const { return pos_; }

 private:
  const std::uint8_t* data_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

}  // namespace kestrel::hal::mavlink
