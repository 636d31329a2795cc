// kestrel-sim (foundation stage): runs the static task table in virtual time with placeholder
// tasks that charge a fixed cost, and prints the per-task table. The closed-loop simulation
// replaces the placeholders with the real pipeline on HAL fakes.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "rtos_shim/clock/clock.h"
#include "rtos_shim/executive/executive.h"

namespace {
using namespace kestrel::rt;

struct Ctx {
  VirtualClock clock;
};

template <std::int64_t CostUs>
void placeholder(void* c, const TaskTick&) {
  static_cast<Ctx*>(c)->clock.advance_ns(CostUs * kNsPerUs);
}

// Minor frame 1/120 s (8333 us): fcu_rx every frame (120 Hz); the 30 Hz tasks every 4th frame.
constexpr std::uint32_t kMinorUs = 8333;
constexpr std::array<TaskSpec, 6> kTasks{{
    {"fcu_rx", 1, 0, 300, &placeholder<100>},
    {"vision", 4, 0, 6000, &placeholder<3000>},
    {"control", 4, 1, 300, &placeholder<50>},
    {"fcu_tx", 4, 1, 200, &placeholder<30>},
    {"recorder", 12, 2, 1000, &placeholder<200>},
    {"health", 120, 3, 100, &placeholder<10>},
}};
static_assert(feasible(kTasks, kMinorUs), "task table does not fit its minor frame");
}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--duration") == 0 && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--help") == 0) {
      std::printf("usage: kestrel-sim [--duration S]\n");
      return 0;
    } else {
      std::fprintf(stderr, "kestrel-sim: unknown argument '%s' (try --help)\n", argv[i]);
      return 2;
    }
  }
  static Ctx ctx;
  Executive ex(kTasks, kMinorUs, ctx.clock, &ctx);
  ex.start(0);
  const auto frames = static_cast<std::uint64_t>(seconds * 1e6 / kMinorUs);
  ex.run_frames(frames);
  std::printf("kestrel-sim: %.1f s of virtual time, placeholder tasks (foundation stage)\n", seconds);
  ex.print_table(stdout);
  return 0;
}
