// Fixed-capacity object pool: N slots inside the object, acquire() hands out a free slot
// (nullptr when exhausted, never the heap), release() returns it (kInvalidArgument for a
// pointer that is not a live slot of this pool, so a double release is caught).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "rtos_shim/containers/status.h"

namespace kestrel::rt {

template <typename T, std::size_t N>
class ObjectPool {
  static_assert(N > 0 && N <= 65535, "ObjectPool capacity must be in 1..65535");

 public:
  static constexpr std::size_t kCapacity = N;

  ObjectPool() {
    for (std::size_t i = 0; i < N; ++i) free_[i] = static_cast<std::uint16_t>(N - 1 - i);
  }
  ObjectPool(const ObjectPool&) = delete;
  ObjectPool& operator=(const ObjectPool&) = delete;

  T* acquire() {
    if (free_count_ == 0) return nullptr;
    const std::uint16_t i = free_[--free_count_];
    live_[i] = true;
    slots_[i] = T{};
    return &slots_[i];
  }
  Status release(const T* p) {
    const std::ptrdiff_t i = index_of(p);
    if (i < 0 || !live_[static_cast<std::size_t>(i)]) return Status::kInvalidArgument;
    live_[static_cast<std::size_t>(i)] = false;
    free_[free_count_++] = static_cast<std::uint16_t>(i);
    return Status::kOk;
  }
  // Slot index of p, or -1 if p is not a slot of this pool.
  std::ptrdiff_t index_of(const T* p) const {
    if (p < slots_.data() || p >= slots_.data() + N) return -1;
    return p - slots_.data();
  }
  bool live(std::size_t i) const { return i < N && live_[i]; }
  T& slot(std::size_t i) { return slots_[i]; }
  std::size_t in_use() const { return N - free_count_; }
  std::size_t available() const { return free_count_; }

 private:
  std::array<T, N> slots_{};
  std::array<bool, N> live_{};
  std::array<std::uint16_t, N> free_{};
  std::size_t free_count_ = N;
};

}  // namespace kestrel::rt
