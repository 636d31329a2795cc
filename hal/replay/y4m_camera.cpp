#include "hal/replay/y4m_camera.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

namespace kestrel::hal::replay {

// --- sources ------------------------------------------------------------------------------
std::size_t MemorySource::read(std::uint8_t* dst, std::size_t n) {
  const std::size_t k = n < n_ - pos_ ? n : n_ - pos_;
  if (k > 0) std::memcpy(dst, data_ + pos_, k);
  pos_ += k;
  return k;
}

bool FdSource::open(const char* path) {
  close();
  failed_ = false;
  fd_ = ::open(path, O_RDONLY | O_CLOEXEC);
  return fd_ >= 0;
}

void FdSource::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  pos_ = len_ = 0;
}

std::size_t FdSource::read(std::uint8_t* dst, std::size_t n) {
  if (fd_ < 0) return 0;
  std::size_t done = 0;
  if (pos_ < len_) {
    const std::size_t k = n < len_ - pos_ ? n : len_ - pos_;
    std::memcpy(dst, buf_.data() + pos_, k);
    pos_ += k;
    done = k;
  }
  while (done < n) {
    const bool direct = n - done >= buf_.size();  // large reads bypass the buffer
    const ssize_t r = direct ? ::read(fd_, dst + done, n - done) : ::read(fd_, buf_.data(), buf_.size());
    if (r < 0) {
      if (errno == EINTR) continue;
      failed_ = true;
      break;
    }
    if (r == 0) break;
    if (direct) {
      done += static_cast<std::size_t>(r);
    } else {
      len_ = static_cast<std::size_t>(r);
      const std::size_t k = n - done < len_ ? n - done : len_;
      std::memcpy(dst + done, buf_.data(), k);
      pos_ = k;
      done += k;
    }
  }
  return done;
}

// --- reader ----------------------------------------------------------------------------------
const char* to_string(Y4mStatus s) {
  switch (s) {
    case Y4mStatus::kOk: return "ok";
    case Y4mStatus::kEndOfStream: return "end of stream";
    case Y4mStatus::kBadMagic: return "not a YUV4MPEG2 file";
    case Y4mStatus::kBadHeader: return "bad stream header";
    case Y4mStatus::kUnsupported: return "unsupported format";
    case Y4mStatus::kBadFrame: return "bad frame header";
    case Y4mStatus::kTruncated: return "truncated frame";
    case Y4mStatus::kIoError: return "i/o error";
  }
  return "?";
}

Y4mStatus Y4mReader::set_error(Y4mStatus s, const char* what) {
  error_ = what;
  return s;
}

Y4mStatus Y4mReader::read_line(char* line, std::size_t& len, bool& eof_at_start) {
  len = 0;
  eof_at_start = false;
  for (;;) {
    std::uint8_t c;
    if (src_->read(&c, 1) != 1) {
      if (src_->failed()) return set_error(Y4mStatus::kIoError, "read error");
      eof_at_start = len == 0;
      return Y4mStatus::kTruncated;
    }
    if (c == '\n') {
      line[len] = '\0';
      return Y4mStatus::kOk;
    }
    if (len == kMaxLine) return set_error(Y4mStatus::kBadHeader, "header line longer than 1024 bytes");
    line[len++] = static_cast<char>(c);
  }
}

Y4mStatus Y4mReader::read_exact(std::uint8_t* dst, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const std::size_t r = src_->read(dst + done, n - done);
    if (r == 0) {
      if (src_->failed()) return set_error(Y4mStatus::kIoError, "read error");
      return set_error(Y4mStatus::kTruncated, "file ends inside a frame");
    }
    done += r;
  }
  return Y4mStatus::kOk;
}

Y4mStatus Y4mReader::skip(std::size_t n) {
  std::uint8_t scratch[512];
  while (n > 0) {
    const std::size_t k = n < sizeof scratch ? n : sizeof scratch;
    const Y4mStatus s = read_exact(scratch, k);
    if (s != Y4mStatus::kOk) return s;
    n -= k;
  }
  return Y4mStatus::kOk;
}

namespace {
// Parses a positive decimal integer occupying all of [s, e); false on junk or overflow.
bool parse_uint(const char* s, const char* e, std::uint32_t max, std::uint32_t& out) {
  if (s == e) return false;
  std::uint64_t v = 0;
  for (const char* p = s; p < e; ++p) {
    if (*p < '0' || *p > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(*p - '0');
    if (v > max) return false;
  }
  out = static_cast<std::uint32_t>(v);
  return true;
}
}  // namespace

Y4mStatus Y4mReader::open(ByteSource& src) {
  src_ = &src;
  hdr_ = Y4mHeader{};
  frames_ = 0;
  error_ = "";
  std::size_t len = 0;
  bool eof = false;
  Y4mStatus s = read_line(line_, len, eof);
  if (s == Y4mStatus::kTruncated) {
    return set_error(eof ? Y4mStatus::kBadMagic : Y4mStatus::kBadHeader,
                     eof ? "empty file" : "stream header has no end of line");
  }
  if (s != Y4mStatus::kOk) return s;
  if (len < 9 || std::memcmp(line_, "YUV4MPEG2", 9) != 0 || (len > 9 && line_[9] != ' ')) {
    return set_error(Y4mStatus::kBadMagic, "missing YUV4MPEG2 signature");
  }
  bool have_w = false, have_h = false, have_f = false;
  const char* p = line_ + 9;
  const char* end = line_ + len;
  while (p < end) {
    if (*p == ' ') {
      ++p;
      continue;
    }
    const char* q = p;
    while (q < end && *q != ' ') ++q;
    const char tag = *p;
    const char* v = p + 1;
    switch (tag) {
      case 'W':
      case 'H': {
        std::uint32_t x = 0;
        if (!parse_uint(v, q, static_cast<std::uint32_t>(kMaxDim), x) || x == 0) {
          return set_error(Y4mStatus::kBadHeader, tag == 'W' ? "bad W (width) tag" : "bad H (height) tag");
        }
        (tag == 'W' ? hdr_.width : hdr_.height) = static_cast<std::int32_t>(x);
        (tag == 'W' ? have_w : have_h) = true;
        break;
      }
      case 'F': {
        const char* colon = v;
        while (colon < q && *colon != ':') ++colon;
        std::uint32_t n = 0, d = 0;
        if (colon == q || !parse_uint(v, colon, 1000000000u, n) || !parse_uint(colon + 1, q, 1000000000u, d) ||
            n == 0 || d == 0) {
          return set_error(Y4mStatus::kBadHeader, "bad F (frame rate) tag");
        }
        hdr_.fps_num = n;
        hdr_.fps_den = d;
        have_f = true;
        break;
      }
      case 'C': {
        const std::size_t n = static_cast<std::size_t>(q - v);
        if (n == 0 || n >= sizeof hdr_.colourspace) {
          return set_error(Y4mStatus::kUnsupported, "unsupported colourspace (C tag)");
        }
        std::memcpy(hdr_.colourspace, v, n);
        hdr_.colourspace[n] = '\0';
        const char* ok420[] = {"420jpeg", "420paldv", "420mpeg2", "420"};
        bool ok = false;
        for (const char* c : ok420) ok |= std::strcmp(hdr_.colourspace, c) == 0;
        if (std::strcmp(hdr_.colourspace, "mono") == 0) {
          hdr_.mono = true;
          ok = true;
        }
        if (!ok) {
          return set_error(Y4mStatus::kUnsupported,
                           "unsupported colourspace: only C420, C420jpeg, C420paldv, C420mpeg2, Cmono");
        }
        break;
      }
      case 'I':
        hdr_.interlace = q > v ? *v : '?';
        break;
      case 'A':
      case 'X':
        break;  // aspect ratio / extension: ignored
      default:
        return set_error(Y4mStatus::kBadHeader, "unknown tag in stream header");
    }
    p = q;
  }
  if (!have_w || !have_h) return set_error(Y4mStatus::kBadHeader, "stream header lacks W or H");
  if (!have_f) return set_error(Y4mStatus::kBadHeader, "stream header lacks F (frame rate)");
  const double fps = static_cast<double>(hdr_.fps_num) / static_cast<double>(hdr_.fps_den);
  if (!(fps >= kMinFps && fps <= kMaxFps)) {
    return set_error(Y4mStatus::kBadHeader, "frame rate (F tag) outside 0.1 .. 1000 frames per second");
  }
  return Y4mStatus::kOk;
}

std::size_t Y4mReader::luma_bytes() const {
  return static_cast<std::size_t>(hdr_.width) * static_cast<std::size_t>(hdr_.height);
}

std::size_t Y4mReader::chroma_plane_bytes() const {
  if (hdr_.mono) return 0;
  return static_cast<std::size_t>((hdr_.width + 1) / 2) * static_cast<std::size_t>((hdr_.height + 1) / 2);
}

Y4mStatus Y4mReader::next_frame(std::uint8_t* y, std::uint8_t* u, std::uint8_t* v) {
  const Y4mStatus s = read_frame_header();
  return s == Y4mStatus::kOk ? read_frame_data(y, u, v) : s;
}

Y4mStatus Y4mReader::read_frame_header() {
  if (src_ == nullptr || hdr_.width == 0) return set_error(Y4mStatus::kBadHeader, "not open");
  std::size_t len = 0;
  bool eof = false;
  Y4mStatus s = read_line(line_, len, eof);
  if (s == Y4mStatus::kTruncated) {
    if (eof) return Y4mStatus::kEndOfStream;
    return set_error(Y4mStatus::kTruncated, "file ends inside a FRAME line");
  }
  if (s == Y4mStatus::kBadHeader) return set_error(Y4mStatus::kBadFrame, "FRAME line longer than 1024 bytes");
  if (s != Y4mStatus::kOk) return s;
  if (len < 5 || std::memcmp(line_, "FRAME", 5) != 0 || (len > 5 && line_[5] != ' ')) {
    return set_error(Y4mStatus::kBadFrame, "expected FRAME marker");
  }
  // Frame parameters (X... tags) are skipped.
  return Y4mStatus::kOk;
}

Y4mStatus Y4mReader::read_frame_data(std::uint8_t* y, std::uint8_t* u, std::uint8_t* v) {
  Y4mStatus s = read_exact(y, luma_bytes());
  if (s != Y4mStatus::kOk) return s;
  const std::size_t c = chroma_plane_bytes();
  if (c > 0) {
    s = u != nullptr ? read_exact(u, c) : skip(c);
    if (s != Y4mStatus::kOk) return s;
    s = v != nullptr ? read_exact(v, c) : skip(c);
    if (s != Y4mStatus::kOk) return s;
  }
  ++frames_;
  return Y4mStatus::kOk;
}

// --- camera ----------------------------------------------------------------------------------
CameraStatus Y4mCamera::fail(Y4mStatus s) {
  status_ = s;
  std::snprintf(message_, sizeof message_, "y4m: %s: %s (after %llu frames)", to_string(s),
                reader_.error(), static_cast<unsigned long long>(reader_.frames()));
  return CameraStatus::kError;
}

CameraStatus Y4mCamera::refuse(const char* what) {
  status_ = Y4mStatus::kBadHeader;
  std::snprintf(message_, sizeof message_, "y4m: %s", what);
  return CameraStatus::kError;
}

std::int64_t Y4mCamera::due_ns(std::uint64_t k) const {
  const double period_ns = 1e9 * static_cast<double>(reader_.header().fps_den) /
                           static_cast<double>(reader_.header().fps_num);
  return start_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * period_ns));
}

CameraStatus Y4mCamera::start(ByteSource& src, std::int64_t start_ns) {
  open_ = false;
  ended_ = false;
  header_pending_ = false;
  start_ns_ = start_ns;
  message_[0] = '\0';
  Y4mStatus s = reader_.open(src);
  if (s != Y4mStatus::kOk) return fail(s);
  const Y4mHeader& h = reader_.header();
  if (h.width > max_w_ || h.height > max_h_) {
    char what[120];
    std::snprintf(what, sizeof what, "%dx%d frames exceed the %dx%d this camera accepts", h.width, h.height,
                  max_w_, max_h_);
    return refuse(what);
  }
  s = reader_.read_frame_header();  // at least one frame
  if (s == Y4mStatus::kEndOfStream) return refuse("the file holds no frame");
  if (s != Y4mStatus::kOk) return fail(s);
  header_pending_ = true;
  info_.width = h.width;
  info_.height = h.height;
  info_.fps = static_cast<float>(static_cast<double>(h.fps_num) / static_cast<double>(h.fps_den));
  info_.chroma = h.mono ? ChromaLayout::kNone : ChromaLayout::kI420;
  status_ = Y4mStatus::kOk;
  open_ = true;
  return CameraStatus::kOk;
}

CameraStatus Y4mCamera::open(const char* path, std::int64_t start_ns, const rt::Clock* pace) {
  close();
  pace_ = pace;
  if (!file_.open(path)) {
    status_ = Y4mStatus::kIoError;
    std::snprintf(message_, sizeof message_, "y4m: cannot open '%s': %s", path, std::strerror(errno));
    return CameraStatus::kError;
  }
  return start(file_, start_ns);
}

CameraStatus Y4mCamera::open_memory(const std::uint8_t* data, std::size_t n, std::int64_t start_ns,
                                   const rt::Clock* pace) {
  close();
  pace_ = pace;
  mem_ = MemorySource(data, n);
  return start(mem_, start_ns);
}

void Y4mCamera::close() {
  file_.close();
  open_ = false;
}

CameraStatus Y4mCamera::grab(FrameBuffer& out, std::int64_t) {
  if (!open_) return status_ == Y4mStatus::kOk ? CameraStatus::kNotStarted : CameraStatus::kError;
  if (ended_) return CameraStatus::kEndOfStream;
  if (status_ != Y4mStatus::kOk) return CameraStatus::kError;
  if (!out.fits(info_.width, info_.height, info_.chroma)) return CameraStatus::kBufferTooSmall;
  const std::int64_t now = pace_ != nullptr ? pace_->now_ns() : 0;
  if (pace_ != nullptr && due_ns(reader_.frames()) > now) return CameraStatus::kNoFrame;
  bool got = false;
  for (int n = 0; n <= kMaxSkip; ++n) {
    if (got && (pace_ == nullptr || due_ns(reader_.frames()) > now)) break;  // the next one is not due
    const std::uint64_t k = reader_.frames();
    Y4mStatus s = header_pending_ ? Y4mStatus::kOk : reader_.read_frame_header();  // buffer untouched until a frame comes
    header_pending_ = false;
    if (s == Y4mStatus::kEndOfStream) {
      ended_ = true;
      if (got) break;
      return CameraStatus::kEndOfStream;
    }
    if (s != Y4mStatus::kOk) return fail(s);
    (void)out.layout(info_.width, info_.height, info_.chroma);
    const FrameView& v = out.view();
    s = reader_.read_frame_data(out.y_mut(), v.chroma == ChromaLayout::kI420 ? out.u_mut() : nullptr,
                                v.chroma == ChromaLayout::kI420 ? out.v_mut() : nullptr);
    if (s != Y4mStatus::kOk) return fail(s);
    out.stamp(due_ns(k), k);
    got = true;
  }
  return CameraStatus::kOk;
}

}  // namespace kestrel::hal::replay
