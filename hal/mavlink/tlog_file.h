// TlogFile: the .tlog on disk. One new file per run, named after the run's start (UTC):
// "<base>-YYYYMMDD-HHMMSS.tlog" for a base "DIR/NAME.tlog" (or "DIR/NAME"), and a size cap with
// rotation: before a flush would take the file past max_bytes, it is closed and the next one,
// "...-2.tlog", "...-3.tlog", is opened, so every file starts at a record and reads on its own
// (QGroundControl, MAVProxy). Never overwrites (O_EXCL: an existing name gets the next number).
// flush() writes (blocking) and may rotate: call it from a low-priority task, never the RT path.
// Paths live in fixed buffers: no heap after open().
#pragma once
#include <cstddef>
#include <cstdint>

#include "hal/mavlink/tlog.h"
#include "rtos_shim/containers/status.h"

namespace kestrel::hal::mavlink {

class TlogFile {
 public:
  static constexpr std::size_t kMaxPath = 512;

  TlogFile() = default;
  ~TlogFile();
  TlogFile(const TlogFile&) = delete;
  TlogFile& operator=(const TlogFile&) = delete;

  // start_unix_s names the run; false + errno_value() when the first file cannot be created.
  bool open(const char* base, std::int64_t start_unix_s, std::uint64_t max_bytes);
  // Writes the writer's pending records (then clears it); rotates first when needed.
  rt::Status flush(TlogWriter& w);
  void close();

  bool is_open() const { return fd_ >= 0; }
  const char* path() const { return path_; }  // the file being written
  std::uint32_t files() const { return files_; }
  std::uint64_t size() const { return size_; }
  int errno_value() const { return errno_; }

 private:
  bool open_next();

  int fd_ = -1;
  int errno_ = 0;
  char stem_[kMaxPath - 32] = {};  // base without ".tlog", plus the run's time
  char path_[kMaxPath] = {};
  std::uint64_t max_bytes_ = 0, size_ = 0;
  std::uint32_t files_ = 0, next_index_ = 1;
};

}  // namespace kestrel::hal::mavlink
