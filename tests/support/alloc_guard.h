// Allocation guard for tests: counts every heap allocation (malloc, calloc, realloc,
// posix_memalign, aligned_alloc, memalign, operator new in all its forms) made while armed,
// by any code in the process, including shared libraries such as OpenCV.
//
// How: rtos_shim/heap (kestrel_rt_heap) interposes the malloc family (forwarding to
// glibc's __libc_* entry points) and replaces the global operator new/delete; under
// ASan/UBSan it uses __sanitizer_install_malloc_and_free_hooks instead. While armed it also
// sets Eigen::internal::set_is_malloc_allowed(false) (EIGEN_RUNTIME_NO_MALLOC).
//
// Use:
//   kestrel::test::AllocGuard g;   // arms
//   loop();                        // code under test
//   REQUIRE(g.count() == 0);       // or: REQUIRE_NO_ALLOC(loop());
#pragma once
#include <cstddef>
#include <cstdint>

namespace kestrel::test {

class AllocGuard {
 public:
  explicit AllocGuard(bool eigen_assert = true);
  ~AllocGuard();
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;

  // Allocations counted since this guard was armed, and the bytes they asked for.
  std::uint64_t count() const;
  std::uint64_t bytes() const;
  void disarm();

 private:
  std::uint64_t start_count_;
  std::uint64_t start_bytes_;
  bool armed_ = true;
  bool eigen_;
};

// Total allocations counted while any guard was armed (process-wide, monotonic).
std::uint64_t armed_allocation_count();
// True if the guard mechanism is live in this build (checked by the guard's own test).
bool alloc_guard_active();

}  // namespace kestrel::test

#define REQUIRE_NO_ALLOC(...)                  \
  do {                                         \
    ::kestrel::test::AllocGuard kestrel_guard_; \
    __VA_ARGS__;                               \
    const auto kestrel_n_ = kestrel_guard_.count(); \
    kestrel_guard_.disarm();                   \
    REQUIRE(kestrel_n_ == 0u);                 \
  } while (0)
