#include <cerrno>
#include <ctime>

#include "rtos_shim/clock/clock.h"

namespace kestrel::rt {
namespace {
std::int64_t read(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}
}  // namespace

std::int64_t PosixClock::now_ns() const { return read(CLOCK_MONOTONIC); }

void PosixClock::sleep_until_ns(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::int64_t ThreadCpuClock::now_ns() const { return read(CLOCK_THREAD_CPUTIME_ID); }

}  // namespace kestrel::rt
