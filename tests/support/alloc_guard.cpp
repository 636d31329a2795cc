#include "tests/support/alloc_guard.h"

#include <cstdlib>

#include <Eigen/Core>

#include "rtos_shim/heap/heap_counter.h"

// The counting itself (malloc interposition, sanitizer hook) is rtos_shim/heap, shared with
// kestrel-sim's report.

namespace kestrel::test {

AllocGuard::AllocGuard(bool eigen_assert)
    : start_count_(rt::heap_allocations()), start_bytes_(rt::heap_bytes()), eigen_(eigen_assert) {
  rt::heap_arm();
  if (eigen_) Eigen::internal::set_is_malloc_allowed(false);
}

AllocGuard::~AllocGuard() { disarm(); }

void AllocGuard::disarm() {
  if (!armed_) return;
  armed_ = false;
  rt::heap_disarm();
  if (eigen_) Eigen::internal::set_is_malloc_allowed(true);
}

std::uint64_t AllocGuard::count() const { return rt::heap_allocations() - start_count_; }
std::uint64_t AllocGuard::bytes() const { return rt::heap_bytes() - start_bytes_; }

std::uint64_t armed_allocation_count() { return rt::heap_allocations(); }

bool alloc_guard_active() {
  AllocGuard g(false);
  void* volatile p = std::malloc(24);
  std::free(p);
  return g.count() == 1 && rt::heap_counter_live();
}

}  // namespace kestrel::test
