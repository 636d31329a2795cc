// kestrel-bench executive: the Application's real task table (fcu_rx, vision, control, fcu_tx,
// health, recorder) on synthetic 640x480 frames (a drifting texture with a moving textured
// target) and a MAVLink autopilot fake (tests/app/app_rig.h), scheduled in virtual time and
// measured with the thread's CPU clock (or wall time with --wall), and each task's measured
// time distribution (median, p99, max, from the executive's TaskStats histogram: bucket upper
// edges, ~9 % resolution) printed against its budget.
//   --seconds S     virtual seconds to run (default 20; start-up included in the statistics)
//   --record DIR    flight recorder on into DIR (recorder task flushes for real)
//   --sync          with --record: fdatasync after each flush (the config default)
//   --flush-kib N   with --record: bytes per recorder run (default 1024, the config default)
//   --wall          measure wall time (includes preemption and I/O waits) instead of CPU time
//   --json          one JSON object per task, then a totals line
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "app/bench/bench.h"
#include "tests/app/app_rig.h"

namespace kestrel::bench {
namespace {

int run(int argc, char** argv) {
  bool json = false, wall = false;
  double seconds = 20;
  test::AppRigOptions o;
  o.flush_kib = 1024;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    else if (!std::strcmp(argv[i], "--wall")) wall = true;
    else if (!std::strcmp(argv[i], "--sync")) o.sync = true;
    else if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--record") && i + 1 < argc) o.record_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--flush-kib") && i + 1 < argc) o.flush_kib = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: kestrel-bench executive [--seconds S] [--record DIR [--sync] [--flush-kib N]] [--wall] "
                   "[--json]\n");
      return 2;
    }
  }
  if (!(seconds > 0) || o.flush_kib < 16) {
    std::fprintf(stderr, "kestrel-bench executive: --seconds must be > 0, --flush-kib >= 16\n");
    return 2;
  }
  cv::setNumThreads(0);  // the firmware's single-core setting
  static rt::ThreadCpuClock cpu;
  static rt::PosixClock posix;
  o.cost_clock = wall ? static_cast<rt::Clock*>(&posix) : static_cast<rt::Clock*>(&cpu);
  auto rig = std::make_unique<test::AppRig>(o);
  if (!rig->ok) {
    std::fprintf(stderr, "kestrel-bench executive: init: %s\n", rig->err.c_str());
    return 1;
  }
  // The statistics cover the whole run, start-up included (the executive's TaskStats cannot be
  // reset from outside): the first frames (feature detection, track births) count in max/p99.
  rig->run_s(seconds);
  rt::Executive& ex = rig->app->executive();
  if (!json)
    std::printf("kestrel-bench executive: Application task table, %.0f s virtual, 640x480 synthetic "
                "frames, %s time%s\n%-10s %8s %9s %8s %10s %10s %10s %10s %8s %6s\n",
                seconds, wall ? "wall" : "thread CPU",
                o.record_dir.empty() ? "" : (o.sync ? ", recorder on (fdatasync)" : ", recorder on (no sync)"), "task",
                "rate_hz", "budget_us", "runs", "median_us", "p99_us", "max_us", "mean_us", "overrun", "fits");
  int over_p99 = 0;
  for (std::size_t i = 0; i < ex.task_count(); ++i) {
    const rt::TaskSpec& t = ex.task(i);
    const rt::TaskStats& s = ex.stats(i);
    const double rate = 1e6 / (static_cast<double>(ex.minor_us()) * t.period);
    const double med = s.percentile_ns(0.5) / 1e3, p99 = s.percentile_ns(0.99) / 1e3, mx = s.max_ns() / 1e3;
    const bool fits = p99 <= t.budget_us;
    over_p99 += fits ? 0 : 1;
    if (json)
      std::printf("{\"bench\":\"executive\",\"task\":\"%s\",\"rate_hz\":%.1f,\"budget_us\":%u,\"runs\":%llu,"
                  "\"median_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,\"mean_us\":%.1f,\"overruns\":%llu,"
                  "\"p99_within_budget\":%s}\n",
                  t.name, rate, t.budget_us, static_cast<unsigned long long>(s.count()), med, p99, mx,
                  s.mean_ns() / 1e3, static_cast<unsigned long long>(s.overruns), fits ? "true" : "false");
    else
      std::printf("%-10s %8.1f %9u %8llu %10.1f %10.1f %10.1f %10.1f %8llu %6s\n", t.name, rate, t.budget_us,
                  static_cast<unsigned long long>(s.count()), med, p99, mx, s.mean_ns() / 1e3,
                  static_cast<unsigned long long>(s.overruns), fits ? "yes" : "NO");
  }
  const auto& c = rig->app->counters();
  std::uint64_t rec_written = 0, rec_dropped = 0;
  if (const auto* r = rig->app->recorder()) {
    (void)rig->app->stop_recording();
    rec_written = r->stats().records_written;
    rec_dropped = r->stats().records_dropped;
  }
  if (json)
    std::printf("{\"bench\":\"executive\",\"stage\":\"totals\",\"frames\":%llu,\"tasks_over_budget_p99\":%d,"
                "\"overruns\":%llu,\"recorder_records\":%llu,\"recorder_dropped\":%llu}\n",
                static_cast<unsigned long long>(c.frames), over_p99,
                static_cast<unsigned long long>(ex.total_overruns()), static_cast<unsigned long long>(rec_written),
                static_cast<unsigned long long>(rec_dropped));
  else {
    std::printf("frames %llu, tasks with p99 over budget: %d, overruns %llu", static_cast<unsigned long long>(c.frames),
                over_p99, static_cast<unsigned long long>(ex.total_overruns()));
    if (!o.record_dir.empty())
      std::printf(", recorder: %llu records written, %llu dropped", static_cast<unsigned long long>(rec_written),
                  static_cast<unsigned long long>(rec_dropped));
    std::printf("\n");
  }
  return 0;
}

}  // namespace

KESTREL_BENCH(executive, "Application task table on synthetic frames: per-task time vs budget", run);

}  // namespace kestrel::bench
