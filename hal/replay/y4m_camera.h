// Y4M camera (replay): reads a YUV4MPEG2 file frame by frame as a hal::Camera. Header tags:
// W, H (any size up to kMaxDim), F<num>:<den> (frame rate; required), I, A (ignored), C
// (420jpeg, 420paldv, 420mpeg2, 420 -> 4:2:0 planar; mono -> grey; default 420jpeg; anything
// else, e.g. 444 or 420p10, is refused) and X<...> (skipped), likewise the parameters of each
// FRAME line. grab() returns the next frame (a recording has no "newest"), stamped
// t_ns = start_ns + k * den/num s, frame_counter = k; kEndOfStream at a clean end of file,
// kError with last_error() for a malformed or truncated file. Refused at open: frame rates
// outside kMinFps .. kMaxFps, a file without a single frame, and sizes above the camera's
// limits (set_max_size; the caller sizes its buffers from the header, so a 16384 x 16384
// header must fail before anything is allocated for it). Paced (a clock given to open): a
// frame is delivered only once the clock reaches its time (start_ns + k * den/num s); a grab
// before that returns kNoFrame (grab never blocks), and frames whose time has passed are
// dropped up to kMaxSkip per grab, as a live camera delivers its newest frame. Unpaced (no
// clock: offline replay) every grab returns the next frame. Y4mReader does the parsing over
// a ByteSource (file descriptor or memory) so it is fuzzable. Capacity: header/frame lines up
// to kMaxLine bytes; frames up to kMaxDim x kMaxDim. No heap (4 KiB read buffer inline).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/interfaces/camera.h"
#include "rtos_shim/clock/clock.h"

namespace kestrel::hal::replay {

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // Reads up to n bytes; returns how many (0: end of data or error).
  virtual std::size_t read(std::uint8_t* dst, std::size_t n) = 0;
  virtual bool failed() const = 0;  // an I/O error (not end of file) happened
};

class MemorySource final : public ByteSource {
 public:
  MemorySource() = default;
  MemorySource(const std::uint8_t* data, std::size_t n) : data_(data), n_(n) {}
  std::size_t read(std::uint8_t* dst, std::size_t n) override;
  bool failed() const override { return false; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t n_ = 0;
  std::size_t pos_ = 0;
};

class FdSource final : public ByteSource {
 public:
  FdSource() = default;
  ~FdSource() override { close(); }
  FdSource(const FdSource&) = delete;
  FdSource& operator=(const FdSource&) = delete;
  bool open(const char* path);
  void close();
  std::size_t read(std::uint8_t* dst, std::size_t n) override;
  bool failed() const override { return failed_; }

 private:
  int fd_ = -1;
  bool failed_ = false;
  std::array<std::uint8_t, 4096> buf_{};
  std::size_t pos_ = 0, len_ = 0;
};

enum class Y4mStatus : std::uint8_t {
  kOk = 0,
  kEndOfStream,
  kBadMagic,       // not "YUV4MPEG2 "
  kBadHeader,      // missing/invalid W, H or F, line too long, bad tag
  kUnsupported,    // colourspace other than 4:2:0 8-bit or mono
  kBadFrame,       // FRAME marker missing or frame line malformed
  kTruncated,      // file ends inside a frame
  kIoError,
};
const char* to_string(Y4mStatus s);

struct Y4mHeader {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::uint32_t fps_num = 0;
  std::uint32_t fps_den = 0;
  bool mono = false;
  char colourspace[16] = "420jpeg";
  char interlace = '?';  // I tag as given ('?' if absent)
};

class Y4mReader {
 public:
  static constexpr std::size_t kMaxLine = 1024;
  static constexpr std::int32_t kMaxDim = 16384;
  static constexpr double kMinFps = 0.1;
  static constexpr double kMaxFps = 1000;

  Y4mStatus open(ByteSource& src);
  const Y4mHeader& header() const { return hdr_; }
  std::size_t luma_bytes() const;
  std::size_t chroma_plane_bytes() const;  // one of U / V; 0 for mono
  // Reads the next frame. y must hold luma_bytes(); u and v chroma_plane_bytes() each, or be
  // nullptr to skip the chroma. kEndOfStream at a clean end.
  Y4mStatus next_frame(std::uint8_t* y, std::uint8_t* u, std::uint8_t* v);
  // The two halves of next_frame(): the FRAME line, then the planes.
  Y4mStatus read_frame_header();
  Y4mStatus read_frame_data(std::uint8_t* y, std::uint8_t* u, std::uint8_t* v);
  std::uint64_t frames() const { return frames_; }
  const char* error() const { return error_; }

 private:
  Y4mStatus read_line(char* line, std::size_t& len, bool& eof_at_start);
  Y4mStatus read_exact(std::uint8_t* dst, std::size_t n);
  Y4mStatus skip(std::size_t n);
  Y4mStatus set_error(Y4mStatus s, const char* what);

  ByteSource* src_ = nullptr;
  Y4mHeader hdr_{};
  std::uint64_t frames_ = 0;
  const char* error_ = "";
  char line_[kMaxLine + 1] = {};
};

class Y4mCamera final : public Camera {
 public:
  Y4mCamera() = default;
  Y4mCamera(const Y4mCamera&) = delete;
  Y4mCamera& operator=(const Y4mCamera&) = delete;

  static constexpr int kMaxSkip = 8;

  // pace: the clock frames are paced against (nullptr: unpaced, every grab gets the next one).
  CameraStatus open(const char* path, std::int64_t start_ns = 0, const rt::Clock* pace = nullptr);
  CameraStatus open_memory(const std::uint8_t* data, std::size_t n, std::int64_t start_ns = 0,
                           const rt::Clock* pace = nullptr);
  // Largest frame open() accepts (default Y4mReader::kMaxDim).
  void set_max_size(std::int32_t width, std::int32_t height) {
    max_w_ = width;
    max_h_ = height;
  }
  void close();
  bool is_open() const { return open_; }
  const Y4mHeader& header() const { return reader_.header(); }
  Y4mStatus last_status() const { return status_; }

  CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) override;
  CameraInfo info() const override { return info_; }
  const char* last_error() const override { return message_; }

 private:
  CameraStatus start(ByteSource& src, std::int64_t start_ns);
  CameraStatus fail(Y4mStatus s);
  CameraStatus refuse(const char* what);
  std::int64_t due_ns(std::uint64_t k) const;

  FdSource file_;
  MemorySource mem_;
  Y4mReader reader_;
  bool open_ = false;
  bool ended_ = false;
  bool header_pending_ = false;  // the next FRAME line was read at open (0-frame check)
  std::int64_t start_ns_ = 0;
  const rt::Clock* pace_ = nullptr;
  std::int32_t max_w_ = Y4mReader::kMaxDim, max_h_ = Y4mReader::kMaxDim;
  CameraInfo info_{};
  Y4mStatus status_ = Y4mStatus::kOk;
  char message_[160] = "";
};

}  // namespace kestrel::hal::replay
