// Process-wide heap-allocation counter: the "no heap after init" rule made measurable.
//
// Linking kestrel_rt_heap into an executable interposes the malloc family (malloc, calloc,
// realloc, memalign, aligned_alloc, posix_memalign, forwarding to glibc's __libc_* entry points)
// and replaces the global operator new/delete, so every allocation in the process is seen,
// shared libraries such as OpenCV included. Under ASan/UBSan (KESTREL_SANITIZE) the sanitizer
// owns malloc; its allocation hook is used instead.
//
// Counting happens while armed (heap_arm() nests) and not paused (HeapPause nests). Used by the
// tests' allocation guard (tests/support/alloc_guard.h) and by kestrel-sim's report. Not for
// firmware binaries: the board build does not link it.
#pragma once
#include <cstdint>

namespace kestrel::rt {

void heap_arm();
void heap_disarm();
bool heap_armed();
std::uint64_t heap_allocations();  // counted so far, process-wide, monotonic
std::uint64_t heap_bytes();        // bytes those allocations asked for
bool heap_counter_live();          // the interposition works in this build (one malloc is seen)

// Pauses counting for a scope (report or debug code that may allocate).
class HeapPause {
 public:
  HeapPause();
  ~HeapPause();
  HeapPause(const HeapPause&) = delete;
  HeapPause& operator=(const HeapPause&) = delete;
};

}  // namespace kestrel::rt
