#include "hal/mavlink/tlog.h"

#include <cerrno>
#include <cstring>
#include <unistd.h>

#include "hal/mavlink/frame.h"

namespace kestrel::hal::mavlink {

rt::Status TlogWriter::append(std::uint64_t t_us, const std::uint8_t* frame, std::size_t n) {
  if (frame == nullptr || n == 0 || n > kMaxFrameLen) return rt::Status::kInvalidArgument;
  if (n_ + kStampLen + n > buf_.size()) {
    ++dropped_;
    return rt::Status::kFull;
  }
  for (int i = 0; i < 8; ++i) buf_[n_ + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(t_us >> (56 - 8 * i));
  std::memcpy(buf_.data() + n_ + kStampLen, frame, n);
  n_ += kStampLen + n;
  ++frames_;
  return rt::Status::kOk;
}

rt::Status TlogWriter::flush(int fd) {
  std::size_t done = 0;
  while (done < n_) {
    const ssize_t w = ::write(fd, buf_.data() + done, n_ - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      // keep what was not written
      std::memmove(buf_.data(), buf_.data() + done, n_ - done);
      n_ -= done;
      return rt::Status::kIoError;
    }
    done += static_cast<std::size_t>(w);
  }
  n_ = 0;
  return rt::Status::kOk;
}

rt::Status TlogReader::next(TlogRecord& out) {
  if (pos_ >= n_) return rt::Status::kEmpty;
  if (n_ - pos_ < TlogWriter::kStampLen + 2) return rt::Status::kInvalidArgument;
  const std::uint8_t* p = data_ + pos_;
  std::uint64_t t = 0;
  for (int i = 0; i < 8; ++i) t = (t << 8) | p[i];
  const std::uint8_t* f = p + TlogWriter::kStampLen;
  const std::size_t avail = n_ - pos_ - TlogWriter::kStampLen;
  std::size_t len = 0;
  if (f[0] == kMagicV2) {
    if (avail < 3) return rt::Status::kInvalidArgument;
    len = kHeaderLenV2 + f[1] + kChecksumLen + ((f[2] & kIflagSigned) ? kSignatureLen : 0);
  } else if (f[0] == kMagicV1) {
    len = kHeaderLenV1 + f[1] + kChecksumLen;
  } else {
    return rt::Status::kInvalidArgument;
  }
  if (len > avail) return rt::Status::kInvalidArgument;
  out.t_us = t;
  out.frame = f;
  out.len = len;
  pos_ += TlogWriter::kStampLen + len;
  return rt::Status::kOk;
}

}  // namespace kestrel::hal::mavlink
