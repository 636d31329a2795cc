// Fixed-capacity FIFO ring buffer with a size-erased base (IRingBuffer<T>).
// push() on a full buffer returns Status::kFull (nothing written); push_overwrite() drops the
// oldest element instead (for "latest N samples" windows). Index 0 is the oldest element.
#pragma once
#include <array>
#include <cstddef>

#include "rtos_shim/containers/static_vector.h"
#include "rtos_shim/containers/status.h"

namespace kestrel::rt {

template <typename T>
class IRingBuffer {
 public:
  IRingBuffer(const IRingBuffer&) = delete;
  IRingBuffer& operator=(const IRingBuffer&) = delete;

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  void clear() { head_ = 0; size_ = 0; }

  Status push(const T& v) {
    if (size_ == capacity_) return Status::kFull;
    data_[(head_ + size_) % capacity_] = v;
    ++size_;
    return Status::kOk;
  }
  // Appends v, dropping the oldest element when full. Returns true if one was dropped.
  bool push_overwrite(const T& v) {
    const bool dropped = size_ == capacity_;
    if (dropped) (void)pop();
    data_[(head_ + size_) % capacity_] = v;
    ++size_;
    return dropped;
  }
  Status pop() {
    if (size_ == 0) return Status::kEmpty;
    head_ = (head_ + 1) % capacity_;
    --size_;
    return Status::kOk;
  }
  Status pop_into(T& out) {
    if (size_ == 0) return Status::kEmpty;
    out = data_[head_];
    return pop();
  }
  // Precondition !empty() / i < size().
  T& front() { return data_[head_]; }
  const T& front() const { return data_[head_]; }
  T& back() { return data_[(head_ + size_ - 1) % capacity_]; }
  const T& back() const { return data_[(head_ + size_ - 1) % capacity_]; }
  T& operator[](std::size_t i) { return data_[(head_ + i) % capacity_]; }
  const T& operator[](std::size_t i) const { return data_[(head_ + i) % capacity_]; }
  T* at(std::size_t i) { return i < size_ ? &(*this)[i] : nullptr; }

 protected:
  IRingBuffer(T* data, std::size_t capacity) : data_(data), capacity_(capacity) {}
  ~IRingBuffer() = default;

 private:
  T* data_;
  std::size_t capacity_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

template <typename T, std::size_t N>
class RingBuffer final : private detail::ArrayStorage<T, N>, public IRingBuffer<T> {
  static_assert(N > 0, "RingBuffer capacity must be positive");

 public:
  static constexpr std::size_t kCapacity = N;
  RingBuffer() : IRingBuffer<T>(this->storage_.data(), N) {}
  RingBuffer(const RingBuffer&) = delete;
  RingBuffer& operator=(const RingBuffer&) = delete;

 private:
  using detail::ArrayStorage<T, N>::storage_;
};

}  // namespace kestrel::rt
