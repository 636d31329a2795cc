// Heap-allocation counter of kestrel-sim (rtos_shim/heap underneath: interposes the malloc family (glibc
// __libc_* forwarding; sanitizer allocator hooks under ASan)) and counts every allocation in
// the process while armed. kestrel-sim arms it after init; the host-only report code (video
// annotation, file output) pauses it, so the count is the firmware path plus the simulated
// world. Not thread-safe beyond relaxed atomics; kestrel-sim is single-threaded.
#pragma once
#include <cstdint>

namespace kestrel::app::sim {

void heap_counter_arm(bool on);
bool heap_counter_armed();
std::uint64_t heap_count();       // allocations while armed
std::uint64_t heap_count_bytes();
bool heap_counter_live();         // the interposition works in this build

// Pauses counting for a scope (report code).
class HeapPause {
 public:
  HeapPause() : was_(heap_counter_armed()) { heap_counter_arm(false); }
  ~HeapPause() { heap_counter_arm(was_); }
  HeapPause(const HeapPause&) = delete;
  HeapPause& operator=(const HeapPause&) = delete;

 private:
  bool was_;
};

}  // namespace kestrel::app::sim
