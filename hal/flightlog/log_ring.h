// Lock-free single-producer / single-consumer byte ring for the flight recorder. The producer
// (the loop) reserves room for a whole record with begin(n), appends its bytes and commit()s;
// the record becomes visible to the consumer atomically at commit (release store of the head).
// If the room is not there begin() returns false and nothing is written (the caller counts a
// drop); it never blocks and never allocates. The consumer (the recorder task) reads committed
// bytes in place (span()) and releases them with consume(). Capacity: a power of two given by
// the caller's storage, allocated once at init. Indices are free-running 64-bit counters.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace kestrel::hal::flightlog {

class LogRing {
 public:
  // capacity must be a power of two >= 64; otherwise valid() is false and begin() always fails.
  LogRing(std::uint8_t* storage, std::size_t capacity)
      : buf_(storage), cap_(capacity), mask_(capacity - 1),
        valid_(storage != nullptr && capacity >= 64 && (capacity & (capacity - 1)) == 0) {}
  LogRing(const LogRing&) = delete;
  LogRing& operator=(const LogRing&) = delete;

  bool valid() const { return valid_; }
  std::size_t capacity() const { return cap_; }

  // ---- producer side ----
  bool begin(std::size_t n) {
    if (!valid_ || n > cap_) return false;
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (cap_ - static_cast<std::size_t>(head - tail) < n) return false;
    wpos_ = head;
    wend_ = head + n;
    return true;
  }
  // Precondition: inside the reservation of the last successful begin() (excess is dropped).
  void append(const void* data, std::size_t n) {
    if (wpos_ + n > wend_) n = static_cast<std::size_t>(wend_ - wpos_);
    const auto* p = static_cast<const std::uint8_t*>(data);
    const std::size_t off = static_cast<std::size_t>(wpos_) & mask_;
    const std::size_t first = n < cap_ - off ? n : cap_ - off;
    std::memcpy(buf_ + off, p, first);
    if (n > first) std::memcpy(buf_, p + first, n - first);
    wpos_ += n;
  }
  void append_zeros(std::size_t n) {
    static constexpr std::uint8_t z[64] = {};
    while (n > 0) {
      const std::size_t k = n < sizeof z ? n : sizeof z;
      append(z, k);
      n -= k;
    }
  }
  // Publishes the reservation (padding any bytes not appended with zeros).
  void commit() {
    if (wpos_ < wend_) append_zeros(static_cast<std::size_t>(wend_ - wpos_));
    head_.store(wend_, std::memory_order_release);
  }

  // ---- consumer side ----
  std::size_t readable() const {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_relaxed));
  }
  // Contiguous committed bytes starting `offset` bytes after the read position (at most max).
  std::size_t span(std::size_t offset, std::size_t max, const std::uint8_t*& p) const {
    const std::size_t avail = readable();
    if (offset >= avail) return 0;
    const std::size_t pos = static_cast<std::size_t>(tail_.load(std::memory_order_relaxed) + offset) & mask_;
    std::size_t n = avail - offset;
    if (n > cap_ - pos) n = cap_ - pos;
    if (n > max) n = max;
    p = buf_ + pos;
    return n;
  }
  void copy_out(std::size_t offset, void* dst, std::size_t n) const {
    auto* d = static_cast<std::uint8_t*>(dst);
    while (n > 0) {
      const std::uint8_t* p = nullptr;
      const std::size_t k = span(offset, n, p);
      if (k == 0) return;
      std::memcpy(d, p, k);
      d += k;
      offset += k;
      n -= k;
    }
  }
  void consume(std::size_t n) { tail_.store(tail_.load(std::memory_order_relaxed) + n, std::memory_order_release); }

 private:
  std::uint8_t* buf_;
  std::size_t cap_;
  std::size_t mask_;
  bool valid_;
  std::uint64_t wpos_ = 0, wend_ = 0;         // producer only
  alignas(64) std::atomic<std::uint64_t> head_{0};  // written by the producer
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // written by the consumer
};

}  // namespace kestrel::hal::flightlog
