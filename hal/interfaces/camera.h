// Camera interface (after ArduPilot's AP_HAL: one pure-virtual interface here, one folder per
// platform: hal/linux/ V4L2, hal/sim/ renderer, hal/replay/ Y4M). grab() copies the NEWEST
// available frame into a caller-owned fixed buffer (FrameBuffer: storage the caller allocated
// once at init; StaticFrameBuffer<W, H> owns it inline). The 8-bit grey Y plane is always
// filled; colour planes (I420 or NV12 chroma) only when the buffer asks for colour and the
// source has it. Capacity limit: whatever the caller's buffer holds; a frame larger than the
// buffer returns kBufferTooSmall and leaves the buffer unchanged. No exceptions, no heap.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

namespace kestrel::hal {

enum class CameraStatus : std::uint8_t {
  kOk = 0,          // a new frame is in the buffer
  kNoFrame,         // nothing newer than the last grab (non-blocking grab)
  kTimeout,         // waited timeout_ns, no frame came
  kEndOfStream,     // recorded source exhausted
  kBufferTooSmall,  // frame does not fit the caller's buffer; nothing written
  kNotStarted,      // device not opened / streaming not started
  kError,           // device or file error; see Camera::last_error()
};

constexpr const char* to_string(CameraStatus s) {
  switch (s) {
    case CameraStatus::kOk: return "ok";
    case CameraStatus::kNoFrame: return "no new frame";
    case CameraStatus::kTimeout: return "timeout";
    case CameraStatus::kEndOfStream: return "end of stream";
    case CameraStatus::kBufferTooSmall: return "buffer too small";
    case CameraStatus::kNotStarted: return "not started";
    case CameraStatus::kError: return "error";
  }
  return "?";
}

// Colour planes carried next to the Y plane.
enum class ChromaLayout : std::uint8_t {
  kNone = 0,  // grey only
  kI420,      // planar 4:2:0: U then V, each ((w+1)/2) x ((h+1)/2)
  kNv12,      // semi-planar 4:2:0: one interleaved UV plane ((w+1)/2 pairs) x ((h+1)/2)
};

// A read-only view of one frame. Pointers stay valid until the next grab into the same buffer.
struct FrameView {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::int32_t stride = 0;               // bytes between rows of y (>= width)
  const std::uint8_t* y = nullptr;       // 8-bit luma / grey
  ChromaLayout chroma = ChromaLayout::kNone;
  const std::uint8_t* u = nullptr;       // kI420: U plane; kNv12: interleaved UV plane
  const std::uint8_t* v = nullptr;       // kI420: V plane; kNv12: nullptr
  std::int32_t chroma_stride = 0;        // bytes between chroma rows
  std::int64_t t_ns = 0;                 // capture time (Clock domain of the source)
  std::uint64_t frame_counter = 0;       // source's frame number; gaps mean dropped frames

  bool valid() const { return y != nullptr && width > 0 && height > 0 && stride >= width; }
  std::uint8_t at(std::int32_t x, std::int32_t yy) const { return y[yy * stride + x]; }
};

// Caller-owned frame storage (size-erased). A camera lays a frame out with layout() and then
// writes the planes through y_mut()/u_mut()/v_mut().
class FrameBuffer {
 public:
  FrameBuffer(std::uint8_t* storage, std::size_t capacity_bytes, bool want_colour = false)
      : storage_(storage), capacity_(capacity_bytes), want_colour_(want_colour) {}
  FrameBuffer(const FrameBuffer&) = delete;
  FrameBuffer& operator=(const FrameBuffer&) = delete;

  static constexpr std::size_t bytes_for(std::int32_t w, std::int32_t h, ChromaLayout c) {
    if (w <= 0 || h <= 0) return 0;
    const std::size_t luma = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    const std::size_t cw = static_cast<std::size_t>((w + 1) / 2);
    const std::size_t ch = static_cast<std::size_t>((h + 1) / 2);
    return c == ChromaLayout::kNone ? luma : luma + 2 * cw * ch;
  }

  // Lays out a tightly packed w x h frame (stride = w). Returns false (view unchanged) when it
  // does not fit. Chroma is dropped (kNone) if the buffer does not want colour.
  bool layout(std::int32_t w, std::int32_t h, ChromaLayout c) {
    if (!want_colour_) c = ChromaLayout::kNone;
    const std::size_t need = bytes_for(w, h, c);
    if (need == 0 || need > capacity_ || storage_ == nullptr) return false;
    view_ = FrameView{};
    view_.width = w;
    view_.height = h;
    view_.stride = w;
    view_.y = storage_;
    view_.chroma = c;
    const std::size_t luma = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    const std::int32_t cw = (w + 1) / 2;
    const std::size_t cplane = static_cast<std::size_t>(cw) * static_cast<std::size_t>((h + 1) / 2);
    if (c == ChromaLayout::kI420) {
      view_.u = storage_ + luma;
      view_.v = storage_ + luma + cplane;
      view_.chroma_stride = cw;
    } else if (c == ChromaLayout::kNv12) {
      view_.u = storage_ + luma;
      view_.chroma_stride = 2 * cw;
    }
    return true;
  }
  bool fits(std::int32_t w, std::int32_t h, ChromaLayout c) const {
    const std::size_t need = bytes_for(w, h, want_colour_ ? c : ChromaLayout::kNone);
    return need != 0 && need <= capacity_ && storage_ != nullptr;
  }

  std::uint8_t* y_mut() { return storage_; }
  std::uint8_t* u_mut() { return const_cast<std::uint8_t*>(view_.u); }
  std::uint8_t* v_mut() { return const_cast<std::uint8_t*>(view_.v); }
  void stamp(std::int64_t t_ns, std::uint64_t frame_counter) {
    view_.t_ns = t_ns;
    view_.frame_counter = frame_counter;
  }

  const FrameView& view() const { return view_; }
  std::size_t capacity() const { return capacity_; }
  bool want_colour() const { return want_colour_; }

 private:
  std::uint8_t* storage_;
  std::size_t capacity_;
  bool want_colour_;
  FrameView view_{};
};

// FrameBuffer with inline storage for frames up to MaxW x MaxH (plus 4:2:0 chroma if Colour).
// Large: allocate it once at init (static or owned by the app), never on a task's stack.
namespace detail {
template <std::size_t N>
struct FrameStorage {  // base-from-member: storage exists before FrameBuffer sees its address
  std::array<std::uint8_t, N> bytes_{};
};
}  // namespace detail

template <std::int32_t MaxW, std::int32_t MaxH, bool Colour = false>
class StaticFrameBuffer final
    : private detail::FrameStorage<FrameBuffer::bytes_for(MaxW, MaxH, Colour ? ChromaLayout::kI420
                                                                             : ChromaLayout::kNone)>,
      public FrameBuffer {
  static_assert(MaxW > 0 && MaxH > 0);

 public:
  static constexpr std::size_t kBytes =
      FrameBuffer::bytes_for(MaxW, MaxH, Colour ? ChromaLayout::kI420 : ChromaLayout::kNone);
  StaticFrameBuffer() : FrameBuffer(this->bytes_.data(), kBytes, Colour) {}
};

struct CameraInfo {
  std::int32_t width = 0;
  std::int32_t height = 0;
  float fps = 0;                           // nominal frame rate; 0 if unknown
  ChromaLayout chroma = ChromaLayout::kNone;  // colour the source can deliver
};

class Camera {
 public:
  virtual ~Camera() = default;
  // Copies the newest frame not yet delivered into `out`. timeout_ns = 0: never blocks
  // (kNoFrame if nothing new); > 0: waits up to that long (kTimeout).
  virtual CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) = 0;
  virtual CameraInfo info() const = 0;
  // Human-readable reason for the last kError (static or member storage; never null).
  virtual const char* last_error() const = 0;
};

}  // namespace kestrel::hal
