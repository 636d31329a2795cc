#include "rtos_shim/executive/executive.h"

namespace kestrel::rt {

Executive::Executive(std::span<const TaskSpec> tasks, std::uint32_t minor_us, Clock& sched, void* ctx,
                     Clock* cost)
    : tasks_(tasks),
      minor_us_(minor_us),
      sched_(sched),
      cost_(cost ? *cost : sched),
      ctx_(ctx),
      slip_tol_ns_(static_cast<std::int64_t>(minor_us) * kNsPerUs / 10) {
  if (tasks.empty() || tasks.size() > kMaxTasks || minor_us == 0) {
    status_ = Status::kInvalidArgument;
    tasks_ = {};
    return;
  }
  for (const auto& t : tasks) {
    if (t.period == 0 || t.phase >= t.period || t.entry == nullptr) {
      status_ = Status::kInvalidArgument;
      tasks_ = {};
      return;
    }
  }
}

void Executive::start(std::int64_t t0_ns) {
  t0_ns_ = t0_ns;
  next_frame_ = 0;
  stop_ = false;
}

Status Executive::run_minor_frame() {
  if (status_ != Status::kOk) return status_;
  const std::int64_t minor_ns = static_cast<std::int64_t>(minor_us_) * kNsPerUs;
  std::int64_t release = t0_ns_ + static_cast<std::int64_t>(next_frame_) * minor_ns;
  sched_.sleep_until_ns(release);
  const std::int64_t woke = sched_.now_ns();

  // Late by one or more whole frames: skip every frame whose successor's release has passed.
  if (woke >= release + minor_ns) {
    const auto late_frames = static_cast<std::uint64_t>((woke - release) / minor_ns);
    for (std::uint64_t f = next_frame_; f < next_frame_ + late_frames; ++f) {
      for (std::size_t i = 0; i < tasks_.size(); ++i) {
        if (due(tasks_[i], f)) ++stats_[i].skips;
      }
    }
    totals_.frames_skipped += late_frames;
    next_frame_ += late_frames;
    release = t0_ns_ + static_cast<std::int64_t>(next_frame_) * minor_ns;
  }

  const std::uint64_t frame = next_frame_;
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const TaskSpec& t = tasks_[i];
    if (!due(t, frame)) continue;
    const std::int64_t start = sched_.now_ns();
    if (start - release > slip_tol_ns_) ++stats_[i].slips;
    const std::int64_t c0 = cost_.now_ns();
    t.entry(ctx_, TaskTick{frame, release, start});
    const std::int64_t dur = cost_.now_ns() - c0;
    stats_[i].record(dur);
    if (dur > static_cast<std::int64_t>(t.budget_us) * kNsPerUs) ++stats_[i].overruns;
  }
  const std::int64_t frame_ns = sched_.now_ns() - release;
  if (frame_ns > totals_.max_frame_ns) totals_.max_frame_ns = frame_ns;
  if (frame_ns > minor_ns) ++totals_.frame_overruns;
  ++totals_.frames_run;
  ++next_frame_;
  return Status::kOk;
}

void Executive::run_frames(std::uint64_t n) {
  const std::uint64_t end = next_frame_ + n;
  while (!stop_ && next_frame_ < end && status_ == Status::kOk) (void)run_minor_frame();
}

std::uint64_t Executive::total_overruns() const {
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < tasks_.size(); ++i) s += stats_[i].overruns;
  return s;
}
std::uint64_t Executive::total_slips() const {
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < tasks_.size(); ++i) s += stats_[i].slips;
  return s;
}
std::uint64_t Executive::total_skips() const {
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < tasks_.size(); ++i) s += stats_[i].skips;
  return s;
}

void Executive::print_table(std::FILE* out) const {
  std::fprintf(out, "%-12s %8s %9s %9s %10s %10s %10s %8s %6s %6s\n", "task", "rate_hz", "budget_us", "runs",
               "mean_us", "p99_us", "max_us", "overrun", "slip", "skip");
  for (std::size_t i = 0; i < tasks_.size(); ++i) {
    const TaskSpec& t = tasks_[i];
    const TaskStats& s = stats_[i];
    const double rate = 1e6 / (static_cast<double>(minor_us_) * t.period);
    std::fprintf(out, "%-12s %8.1f %9u %9llu %10.1f %10.1f %10.1f %8llu %6llu %6llu\n", t.name, rate,
                 t.budget_us, static_cast<unsigned long long>(s.count()), s.mean_ns() / 1e3,
                 s.percentile_ns(0.99) / 1e3, s.max_ns() / 1e3, static_cast<unsigned long long>(s.overruns),
                 static_cast<unsigned long long>(s.slips), static_cast<unsigned long long>(s.skips));
  }
  std::fprintf(out, "frames run %llu, skipped %llu, frame overruns %llu, max frame %.1f us (minor %u us)\n",
               static_cast<unsigned long long>(totals_.frames_run),
               static_cast<unsigned long long>(totals_.frames_skipped),
               static_cast<unsigned long long>(totals_.frame_overruns), totals_.max_frame_ns / 1e3, minor_us_);
}

}  // namespace kestrel::rt
