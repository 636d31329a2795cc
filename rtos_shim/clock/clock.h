// Clock: monotonic time in int64 nanoseconds. PosixClock reads CLOCK_MONOTONIC and sleeps with
// clock_nanosleep(TIMER_ABSTIME); VirtualClock is advanced by its owner (simulation, tests), so
// a run in virtual time is deterministic and as fast as the CPU allows.
#pragma once
#include <cstdint>

namespace kestrel::rt {

constexpr std::int64_t kNsPerUs = 1000;
constexpr std::int64_t kNsPerMs = 1000 * kNsPerUs;
constexpr std::int64_t kNsPerS = 1000 * kNsPerMs;

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() const = 0;
  // Blocks (or, for a virtual clock, jumps) until now_ns() >= t_ns. Never goes backwards.
  virtual void sleep_until_ns(std::int64_t t_ns) = 0;
};

class PosixClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t t_ns) override;
};

// CPU time consumed by the calling thread (CLOCK_THREAD_CPUTIME_ID): for task cost
// measurement in a virtual-time simulation. sleep_until_ns() is not meaningful and returns.
class ThreadCpuClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
  void sleep_until_ns(std::int64_t) override {}
};

class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(std::int64_t start_ns = 0) : t_ns_(start_ns) {}
  std::int64_t now_ns() const override { return t_ns_; }
  void sleep_until_ns(std::int64_t t_ns) override {
    if (t_ns > t_ns_) t_ns_ = t_ns;
  }
  void advance_ns(std::int64_t dt_ns) {
    if (dt_ns > 0) t_ns_ += dt_ns;
  }

 private:
  std::int64_t t_ns_;
};

}  // namespace kestrel::rt
