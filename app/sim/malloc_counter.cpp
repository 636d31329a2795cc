// kestrel-sim's view of the process-wide heap counter in rtos_shim/heap (one interposition for
// the tests' allocation guard and the simulator).
#include "app/sim/malloc_counter.h"

#include "rtos_shim/heap/heap_counter.h"

namespace kestrel::app::sim {
namespace {
bool g_sim_armed = false;  // kestrel-sim is single-threaded
}  // namespace

void heap_counter_arm(bool on) {
  if (on == g_sim_armed) return;
  g_sim_armed = on;
  if (on) rt::heap_arm();
  else rt::heap_disarm();
}
bool heap_counter_armed() { return g_sim_armed; }
std::uint64_t heap_count() { return rt::heap_allocations(); }
std::uint64_t heap_count_bytes() { return rt::heap_bytes(); }
bool heap_counter_live() { return rt::heap_counter_live(); }

}  // namespace kestrel::app::sim
