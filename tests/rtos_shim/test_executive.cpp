// Cyclic executive behaviour under a virtual clock: tasks "cost" time by advancing the clock.
#include <catch2/catch.hpp>

#include <array>

#include "rtos_shim/clock/clock.h"
#include "rtos_shim/executive/executive.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::rt;

namespace {
struct World {
  VirtualClock clock;
  std::array<std::int64_t, 4> cost_ns{};  // what each task costs per run
  std::array<int, 4> runs{};
  std::array<std::uint64_t, 4> last_frame{};
};

template <int I>
void task(void* ctx, const TaskTick& tick) {
  auto* w = static_cast<World*>(ctx);
  ++w->runs[I];
  w->last_frame[I] = tick.frame;
  w->clock.advance_ns(w->cost_ns[I]);
}

void noop(void*, const TaskTick&) {}

// 1 ms minor frame: fast at 1 kHz, mid at 250 Hz (phase 1), slow at 100 Hz (phase 3).
constexpr std::uint32_t kMinorUs = 1000;
constexpr std::array<TaskSpec, 3> kTable{{
    {"fast", 1, 0, 300, &task<0>},
    {"mid", 4, 1, 400, &task<1>},
    {"slow", 10, 3, 200, &task<2>},
}};
static_assert(major_frame_length(kTable) == 20);
static_assert(feasible(kTable, kMinorUs));

// Infeasible: in frame 0 both tasks are due and 600 + 500 > 1000.
constexpr std::array<TaskSpec, 2> kTooMuch{{{"a", 2, 0, 600, &noop}, {"b", 4, 0, 500, &noop}}};
static_assert(!feasible(kTooMuch, kMinorUs));
// Feasible once b is moved off a's frames by its phase.
constexpr std::array<TaskSpec, 2> kPhased{{{"a", 2, 0, 600, &noop}, {"b", 4, 1, 500, &noop}}};
static_assert(feasible(kPhased, kMinorUs));
// A phase outside the period is not a valid table.
constexpr std::array<TaskSpec, 1> kBadPhase{{{"a", 2, 2, 1, &noop}}};
static_assert(!feasible(kBadPhase, kMinorUs));
}  // namespace

TEST_CASE("executive releases each task at its rate and phase") {
  World w;
  Executive ex(kTable, kMinorUs, w.clock, &w);
  REQUIRE(ex.status() == Status::kOk);
  ex.start(0);
  ex.run_frames(100);
  REQUIRE(w.runs[0] == 100);
  REQUIRE(w.runs[1] == 25);
  REQUIRE(w.runs[2] == 10);
  REQUIRE(w.last_frame[2] == 93);
  REQUIRE(ex.total_overruns() == 0);
  REQUIRE(ex.total_slips() == 0);
  REQUIRE(ex.totals().frames_skipped == 0);
  REQUIRE(w.clock.now_ns() == 99 * kNsPerMs);  // slept to each release, never beyond
}

TEST_CASE("a task running past its budget counts an overrun and its duration statistics") {
  World w;
  w.cost_ns = {100'000, 450'000, 50'000, 0};  // mid exceeds its 400 us budget
  Executive ex(kTable, kMinorUs, w.clock, &w);
  ex.start(0);
  ex.run_frames(40);
  REQUIRE(ex.stats(1).overruns == 10);
  REQUIRE(ex.stats(0).overruns == 0);
  REQUIRE(ex.stats(1).count() == 10);
  REQUIRE(ex.stats(1).max_ns() == 450'000);
  REQUIRE(ex.stats(1).mean_ns() == 450'000);
  REQUIRE(ex.stats(0).min_ns() == 100'000);
  // The frames still fit (100 + 450 + 50 < 1000 us): no skips. But in frames 13 and 33, where
  // mid and slow are both due, slow starts 550 us after release: two slips for slow only.
  REQUIRE(ex.stats(2).slips == 2);
  REQUIRE(ex.stats(0).slips + ex.stats(1).slips == 0);
  REQUIRE(ex.totals().frames_skipped == 0);
  REQUIRE(ex.totals().max_frame_ns == 600'000);
}

TEST_CASE("a task released late beyond the tolerance counts a slip") {
  World w;
  // fast costs 300 us; in frames where mid (phase 1) runs it starts 300 us after release.
  w.cost_ns = {300'000, 10'000, 10'000, 0};
  Executive ex(kTable, kMinorUs, w.clock, &w);
  ex.set_slip_tolerance_ns(200'000);
  ex.start(0);
  ex.run_frames(20);
  REQUIRE(ex.stats(1).slips == 5);  // every mid release started 300 us late
  REQUIRE(ex.stats(2).slips == 2);
  REQUIRE(ex.stats(0).slips == 0);
  ex.set_slip_tolerance_ns(400'000);
  ex.run_frames(20);
  REQUIRE(ex.stats(1).slips == 5);  // within the wider tolerance: no new slips
}

TEST_CASE("a late frame skips the missed releases and never bursts to catch up") {
  World w;
  Executive ex(kTable, kMinorUs, w.clock, &w);
  ex.start(0);
  ex.run_frames(5);  // frames 0..4
  REQUIRE(w.runs[0] == 5);
  // A stall: the process wakes 3.5 frames after the release of frame 5.
  w.clock.advance_ns(5 * kNsPerMs + 3'500'000 - w.clock.now_ns());
  REQUIRE(ex.run_minor_frame() == Status::kOk);
  // Frames 5, 6, 7 are skipped, frame 8 (the newest released) runs once.
  REQUIRE(ex.totals().frames_skipped == 3);
  REQUIRE(w.runs[0] == 6);
  REQUIRE(w.last_frame[0] == 8);
  REQUIRE(ex.stats(0).skips == 3);
  REQUIRE(ex.stats(1).skips == 1);  // mid was due in frame 5
  REQUIRE(ex.stats(2).skips == 0);
  // Frame 8 itself started 500 us after its release: a slip for fast (tolerance 100 us).
  REQUIRE(ex.stats(0).slips == 1);
  // The next frame runs on schedule, once.
  REQUIRE(ex.run_minor_frame() == Status::kOk);
  REQUIRE(w.runs[0] == 7);
  REQUIRE(w.last_frame[0] == 9);
  REQUIRE(w.clock.now_ns() == 9 * kNsPerMs);
}

TEST_CASE("a frame whose tasks run past the frame counts a frame overrun, then the next is skipped") {
  World w;
  w.cost_ns = {1'600'000, 0, 0, 0};  // fast runs for 1.6 frames
  Executive ex(kTable, kMinorUs, w.clock, &w);
  ex.start(0);
  REQUIRE(ex.run_minor_frame() == Status::kOk);  // frame 0 ends at 1.6 ms
  REQUIRE(ex.totals().frame_overruns == 1);
  // Frame 1 (released at 1.0 ms) is late but its successor's release (2.0 ms) has not passed:
  // it runs at once, late (a slip), and is not skipped.
  REQUIRE(ex.run_minor_frame() == Status::kOk);
  REQUIRE(ex.totals().frames_skipped == 0);
  REQUIRE(w.last_frame[0] == 1);
  REQUIRE(ex.stats(0).slips == 1);  // frame 1 started 600 us after its release
  REQUIRE(ex.stats(0).overruns == 2);
}

TEST_CASE("an invalid table is refused at run time too") {
  World w;
  constexpr std::array<TaskSpec, 1> bad{{{"x", 0, 0, 10, &noop}}};
  Executive ex(bad, kMinorUs, w.clock, &w);
  REQUIRE(ex.status() == Status::kInvalidArgument);
  REQUIRE(ex.run_minor_frame() == Status::kInvalidArgument);
}

TEST_CASE("percentiles come from the histogram within its resolution") {
  TaskStats s;
  for (int i = 1; i <= 1000; ++i) s.record(i * 1000);  // 1 us .. 1 ms
  const double p99 = static_cast<double>(s.percentile_ns(0.99));
  REQUIRE(p99 >= 990'000 * 0.999);
  REQUIRE(p99 <= 990'000 * 1.10);
  const double p50 = static_cast<double>(s.percentile_ns(0.5));
  REQUIRE(p50 >= 500'000 * 0.999);
  REQUIRE(p50 <= 500'000 * 1.10);
  REQUIRE(s.percentile_ns(1.0) == 1'000'000);
}

TEST_CASE("running the executive does not allocate") {
  World w;
  w.cost_ns = {10, 20, 30, 0};
  Executive ex(kTable, kMinorUs, w.clock, &w);
  ex.start(0);
  REQUIRE_NO_ALLOC(ex.run_frames(10'000));
  REQUIRE(w.runs[0] == 10'000);
}
