#include "tests/support/alloc_guard.h"

#include <atomic>
#include <cstdlib>
#include <new>

#include <Eigen/Core>

namespace {
std::atomic<int> g_armed{0};
std::atomic<std::uint64_t> g_count{0};
std::atomic<std::uint64_t> g_bytes{0};

inline void note(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed) > 0) {
    g_count.fetch_add(1, std::memory_order_relaxed);
    g_bytes.fetch_add(n, std::memory_order_relaxed);
  }
}
}  // namespace

#if defined(KESTREL_SANITIZE)
// Sanitizer runtimes own malloc; they call these hooks on every allocation.
#include <sanitizer/allocator_interface.h>
namespace {
void on_malloc(const volatile void*, std::size_t n) { note(n); }
void on_free(const volatile void*) {}
struct HookInstaller {
  HookInstaller() { __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free); }
} g_hooks;
}  // namespace
#else
// Interpose the malloc family for the whole process (shared libraries included).
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note(n);
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  note(a * b);
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  note(n);
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t al, std::size_t n) {
  note(n);
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  note(n);
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  note(n);
  void* p = __libc_memalign(al, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}  // extern "C"

// operator new goes through malloc above, so it is counted once there.
void* operator new(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void* operator new(std::size_t n, std::align_val_t al) {
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(al), n ? n : 1) != 0) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t al) { return operator new(n, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace kestrel::test {

AllocGuard::AllocGuard(bool eigen_assert)
    : start_count_(g_count.load()), start_bytes_(g_bytes.load()), eigen_(eigen_assert) {
  g_armed.fetch_add(1);
  if (eigen_) Eigen::internal::set_is_malloc_allowed(false);
}

AllocGuard::~AllocGuard() { disarm(); }

void AllocGuard::disarm() {
  if (!armed_) return;
  armed_ = false;
  g_armed.fetch_sub(1);
  if (eigen_) Eigen::internal::set_is_malloc_allowed(true);
}

std::uint64_t AllocGuard::count() const { return g_count.load() - start_count_; }
std::uint64_t AllocGuard::bytes() const { return g_bytes.load() - start_bytes_; }

std::uint64_t armed_allocation_count() { return g_count.load(); }

bool alloc_guard_active() {
  AllocGuard g(false);
  void* volatile p = std::malloc(24);
  std::free(p);
  return g.count() == 1;
}

}  // namespace kestrel::test
