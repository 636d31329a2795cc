// Static cyclic executive (after AP_Scheduler and F' rate groups).
//
// A task table is a constexpr array of TaskSpec {name, period, phase, budget_us, entry}; period
// and phase count minor frames. The major frame is the LCM of the periods. feasible() checks,
// at compile time, that in every minor frame of the major frame the budgets of the tasks due
// fit inside the minor frame: use it in a static_assert next to the table.
//
// Run-time policy for a late frame: each minor frame k has a release time t0 + k * minor.
// The executive sleeps until the release, then runs the due tasks in table order and measures
// each against its budget (overrun). A task started later than release + slip tolerance counts
// a slip. If the executive wakes up past the release of the next frame (the previous frame ran
// long or the process was stalled), the frames whose release has fully passed are SKIPPED:
// their tasks are not run and count a skip each. It never bursts to catch up; it resumes with
// the newest frame whose release time has passed.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <span>

#include "rtos_shim/clock/clock.h"
#include "rtos_shim/containers/static_vector.h"
#include "rtos_shim/executive/task_stats.h"

namespace kestrel::rt {

struct TaskTick {
  std::uint64_t frame;     // minor frame index since start
  std::int64_t release_ns; // release time of this frame
  std::int64_t start_ns;   // when this task started
};

using TaskEntry = void (*)(void* ctx, const TaskTick& tick);

struct TaskSpec {
  const char* name;
  std::uint32_t period;  // in minor frames, >= 1
  std::uint32_t phase;   // in minor frames, < period
  std::uint32_t budget_us;
  TaskEntry entry;
};

constexpr bool due(const TaskSpec& t, std::uint64_t frame) {
  return t.period > 0 && frame % t.period == t.phase;
}

template <std::size_t N>
constexpr std::uint64_t major_frame_length(const std::array<TaskSpec, N>& table) {
  std::uint64_t l = 1;
  for (const auto& t : table) l = std::lcm(l, static_cast<std::uint64_t>(t.period == 0 ? 1 : t.period));
  return l;
}

// True if every period >= 1, every phase < period, and in every minor frame of the major frame
// the budgets of the due tasks sum to at most minor_us. A null entry is refused by the
// Executive's constructor, not here: GCC cannot fold a function pointer's null check in a
// constant expression under -fsanitize=address,undefined.
template <std::size_t N>
constexpr bool feasible(const std::array<TaskSpec, N>& table, std::uint32_t minor_us) {
  for (const auto& t : table) {
    if (t.period == 0 || t.phase >= t.period) return false;
  }
  const std::uint64_t major = major_frame_length(table);
  for (std::uint64_t f = 0; f < major; ++f) {
    std::uint64_t sum = 0;
    for (const auto& t : table) {
      if (due(t, f)) sum += t.budget_us;
    }
    if (sum > minor_us) return false;
  }
  return true;
}

struct ExecutiveStats {
  std::uint64_t frames_run = 0;
  std::uint64_t frames_skipped = 0;
  std::uint64_t frame_overruns = 0;  // a minor frame's tasks together ran past the frame
  std::int64_t max_frame_ns = 0;     // longest time from release to the end of the last task
};

class Executive {
 public:
  static constexpr std::size_t kMaxTasks = 32;

  // sched: the clock releases are timed by (real or virtual).
  // cost:  the clock task durations are measured with; defaults to sched. A simulation in
  //        virtual time passes a ThreadCpuClock here to measure real cost against budgets.
  Executive(std::span<const TaskSpec> tasks, std::uint32_t minor_us, Clock& sched, void* ctx,
            Clock* cost = nullptr);

  // Status::kInvalidArgument if the table was empty, too long or infeasible at construction.
  Status status() const { return status_; }

  void start(std::int64_t t0_ns);  // release of frame 0
  void start() { start(sched_.now_ns()); }
  // Waits for the next release and runs one minor frame (or skips late frames, see above).
  Status run_minor_frame();
  // Runs until n minor frames have been run or skipped, or stop() was called.
  void run_frames(std::uint64_t n);
  void stop() { stop_ = true; }
  bool stopped() const { return stop_; }

  std::uint64_t next_frame() const { return next_frame_; }
  std::uint32_t minor_us() const { return minor_us_; }
  std::int64_t slip_tolerance_ns() const { return slip_tol_ns_; }
  void set_slip_tolerance_ns(std::int64_t t) { slip_tol_ns_ = t; }

  std::size_t task_count() const { return tasks_.size(); }
  const TaskSpec& task(std::size_t i) const { return tasks_[i]; }
  const TaskStats& stats(std::size_t i) const { return stats_[i]; }
  const ExecutiveStats& totals() const { return totals_; }
  std::uint64_t total_overruns() const;
  std::uint64_t total_slips() const;
  std::uint64_t total_skips() const;

  // Writes the per-task table (rate, budget, count, mean/p99/max, overruns, slips, skips).
  void print_table(std::FILE* out) const;

 private:
  std::span<const TaskSpec> tasks_;
  std::uint32_t minor_us_;
  Clock& sched_;
  Clock& cost_;
  void* ctx_;
  Status status_ = Status::kOk;
  std::int64_t t0_ns_ = 0;
  std::int64_t slip_tol_ns_;
  std::uint64_t next_frame_ = 0;
  bool stop_ = false;
  std::array<TaskStats, kMaxTasks> stats_{};
  ExecutiveStats totals_{};
};

}  // namespace kestrel::rt
