// Fixed-capacity vector with a size-erased base (after ETL's ivector<T> / vector<T, N>).
// StaticVector<T, N> owns storage for N elements inside the object (no heap, ever);
// functions take IVector<T>& so they need not be templated on the capacity.
// push/emplace/insert/resize beyond capacity return Status::kFull and change nothing.
// Elements live in a std::array<T, N> (T must be default-constructible); size() of them are valid.
#pragma once
#include <array>
#include <cstddef>
#include <utility>

#include "rtos_shim/containers/status.h"

namespace kestrel::rt {

template <typename T>
class IVector {
 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  IVector(const IVector&) = delete;
  IVector& operator=(const IVector&) = delete;

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  std::size_t available() const { return capacity_ - size_; }

  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

  // Precondition i < size(); checked by at().
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T* at(std::size_t i) { return i < size_ ? data_ + i : nullptr; }
  const T* at(std::size_t i) const { return i < size_ ? data_ + i : nullptr; }
  T& back() { return data_[size_ - 1]; }
  const T& back() const { return data_[size_ - 1]; }

  void clear() { size_ = 0; }

  Status push_back(const T& v) {
    if (size_ == capacity_) return Status::kFull;
    data_[size_++] = v;
    return Status::kOk;
  }
  template <typename... A>
  Status emplace_back(A&&... a) {
    if (size_ == capacity_) return Status::kFull;
    data_[size_++] = T{std::forward<A>(a)...};
    return Status::kOk;
  }
  // Appends a default element and returns it, or nullptr when full.
  T* append() {
    if (size_ == capacity_) return nullptr;
    data_[size_] = T{};
    return data_ + size_++;
  }
  Status pop_back() {
    if (size_ == 0) return Status::kEmpty;
    --size_;
    return Status::kOk;
  }
  Status resize(std::size_t n) {
    if (n > capacity_) return Status::kFull;
    for (std::size_t i = size_; i < n; ++i) data_[i] = T{};
    size_ = n;
    return Status::kOk;
  }
  // Order-preserving erase.
  Status erase(std::size_t i) {
    if (i >= size_) return Status::kOutOfRange;
    for (std::size_t k = i + 1; k < size_; ++k) data_[k - 1] = std::move(data_[k]);
    --size_;
    return Status::kOk;
  }
  // O(1) erase: the last element takes the place of element i.
  Status erase_unordered(std::size_t i) {
    if (i >= size_) return Status::kOutOfRange;
    if (i != size_ - 1) data_[i] = std::move(data_[size_ - 1]);
    --size_;
    return Status::kOk;
  }
  Status insert(std::size_t i, const T& v) {
    if (i > size_) return Status::kOutOfRange;
    if (size_ == capacity_) return Status::kFull;
    for (std::size_t k = size_; k > i; --k) data_[k] = std::move(data_[k - 1]);
    data_[i] = v;
    ++size_;
    return Status::kOk;
  }
  // Copies other into this; kFull (and nothing copied) if it does not fit.
  Status assign(const IVector& other) {
    if (other.size_ > capacity_) return Status::kFull;
    for (std::size_t i = 0; i < other.size_; ++i) data_[i] = other.data_[i];
    size_ = other.size_;
    return Status::kOk;
  }
  // Removes every element for which pred(e) is true, keeping order; returns how many.
  template <typename Pred>
  std::size_t erase_if(Pred pred) {
    std::size_t w = 0;
    for (std::size_t r = 0; r < size_; ++r) {
      if (!pred(data_[r])) {
        if (w != r) data_[w] = std::move(data_[r]);
        ++w;
      }
    }
    const std::size_t removed = size_ - w;
    size_ = w;
    return removed;
  }

 protected:
  IVector(T* data, std::size_t capacity) : data_(data), capacity_(capacity) {}
  ~IVector() = default;

 private:
  T* data_;
  std::size_t size_ = 0;
  std::size_t capacity_;
};

namespace detail {
// Holds the elements; a base listed before the size-erased base, so it is constructed first.
template <typename T, std::size_t N>
struct ArrayStorage {
  std::array<T, N> storage_{};
};
}  // namespace detail

template <typename T, std::size_t N>
class StaticVector final : private detail::ArrayStorage<T, N>, public IVector<T> {
  static_assert(N > 0, "StaticVector capacity must be positive");

 public:
  static constexpr std::size_t kCapacity = N;
  StaticVector() : IVector<T>(this->storage_.data(), N) {}
  StaticVector(const StaticVector& o) : detail::ArrayStorage<T, N>(), IVector<T>(this->storage_.data(), N) { (void)this->assign(o); }
  StaticVector& operator=(const StaticVector& o) {
    if (this != &o) (void)this->assign(o);
    return *this;
  }
  ~StaticVector() = default;

 private:
  using detail::ArrayStorage<T, N>::storage_;
};

}  // namespace kestrel::rt
