#include "rtos_shim/heap/heap_counter.h"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<int> g_armed{0};
std::atomic<int> g_paused{0};
std::atomic<std::uint64_t> g_count{0};
std::atomic<std::uint64_t> g_bytes{0};

inline void note(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed) > 0 && g_paused.load(std::memory_order_relaxed) == 0) {
    g_count.fetch_add(1, std::memory_order_relaxed);
    g_bytes.fetch_add(n, std::memory_order_relaxed);
  }
}
}  // namespace

#if defined(KESTREL_SANITIZE)
// The sanitizer runtime owns malloc and calls this hook on every allocation. GCC 12 ships the
// runtime but not <sanitizer/allocator_interface.h>, so the one function is declared here.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t n) { note(n); }
void on_free(const volatile void*) {}
struct HookInstaller {
  HookInstaller() { __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free); }
} g_hooks;
}  // namespace
#else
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

namespace kestrel::rt {

void heap_arm() { g_armed.fetch_add(1); }
void heap_disarm() { g_armed.fetch_sub(1); }
bool heap_armed() { return g_armed.load() > 0; }
std::uint64_t heap_allocations() { return g_count.load(); }
std::uint64_t heap_bytes() { return g_bytes.load(); }

bool heap_counter_live() {
  heap_arm();
  const int paused = g_paused.exchange(0);
  const std::uint64_t before = heap_allocations();
  void* volatile p = std::malloc(24);
  std::free(p);
  const bool live = heap_allocations() > before;
  g_paused.store(paused);
  heap_disarm();
  return live;
}

HeapPause::HeapPause() { g_paused.fetch_add(1); }
HeapPause::~HeapPause() { g_paused.fetch_sub(1); }

}  // namespace kestrel::rt
