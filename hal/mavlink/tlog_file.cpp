#include "hal/mavlink/tlog_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace kestrel::hal::mavlink {

TlogFile::~TlogFile() { close(); }

void TlogFile::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool TlogFile::open(const char* base, std::int64_t start_unix_s, std::uint64_t max_bytes) {
  close();
  files_ = 0;
  next_index_ = 1;
  max_bytes_ = max_bytes;
  if (base == nullptr || base[0] == '\0') {
    errno_ = EINVAL;
    return false;
  }
  std::size_t n = std::strlen(base);
  if (n >= 5 && std::strcmp(base + n - 5, ".tlog") == 0) n -= 5;
  const std::time_t t = static_cast<std::time_t>(start_unix_s);
  std::tm tm{};
  if (::gmtime_r(&t, &tm) == nullptr) {
    errno_ = EINVAL;
    return false;
  }
  const int w = std::snprintf(stem_, sizeof stem_, "%.*s-%04d%02d%02d-%02d%02d%02d", static_cast<int>(n), base,
                              tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec);
  if (w < 0 || static_cast<std::size_t>(w) >= sizeof stem_) {
    errno_ = ENAMETOOLONG;
    return false;
  }
  return open_next();
}

bool TlogFile::open_next() {
  close();
  for (int guard = 0; guard < 1000; ++guard) {
    const std::uint32_t k = next_index_++;
    if (k == 1) {
      std::snprintf(path_, sizeof path_, "%s.tlog", stem_);
    } else {
      std::snprintf(path_, sizeof path_, "%s-%u.tlog", stem_, static_cast<unsigned>(k));
    }
    fd_ = ::open(path_, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd_ >= 0) {
      ++files_;
      size_ = 0;
      return true;
    }
    if (errno != EEXIST) break;
  }
  errno_ = errno;
  return false;
}

rt::Status TlogFile::flush(TlogWriter& w) {
  if (fd_ < 0) return rt::Status::kIoError;
  if (w.size() == 0) return rt::Status::kOk;
  if (max_bytes_ > 0 && size_ > 0 && size_ + w.size() > max_bytes_ && !open_next()) return rt::Status::kIoError;
  const std::size_t n = w.size();
  const rt::Status s = w.flush(fd_);
  if (s == rt::Status::kOk) size_ += n;
  return s;
}

}  // namespace kestrel::hal::mavlink
