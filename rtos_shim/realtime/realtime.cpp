#include "rtos_shim/realtime/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace kestrel::rt {
namespace {
Status fail(int e, const char* what, const char* hint, char* err, std::size_t n) {
  if (err && n) std::snprintf(err, n, "%s failed: %s%s%s", what, std::strerror(e), hint[0] ? "; " : "", hint);
  return (e == EPERM || e == EACCES) ? Status::kNotPermitted : Status::kInvalidArgument;
}
}  // namespace

Status set_fifo_priority(int priority, char* err, std::size_t n) {
  const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
  if (priority < lo || priority > hi) {
    if (err && n) std::snprintf(err, n, "SCHED_FIFO priority %d outside %d..%d", priority, lo, hi);
    return Status::kOutOfRange;
  }
  sched_param sp{};
  sp.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (e != 0)
    return fail(e, "SCHED_FIFO", "needs root or CAP_SYS_NICE (or an rtprio limit in /etc/security/limits.conf)",
                err, n);
  return Status::kOk;
}

Status lock_memory(char* err, std::size_t n) {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    return fail(errno, "mlockall", "needs root or CAP_IPC_LOCK (or a memlock limit in /etc/security/limits.conf)",
                err, n);
  return Status::kOk;
}

Status set_cpu_affinity(int cpu, char* err, std::size_t n) {
  const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
  if (cpu < 0 || cpu >= ncpu) {
    if (err && n) std::snprintf(err, n, "CPU %d does not exist (this machine has %ld)", cpu, ncpu);
    return Status::kOutOfRange;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (e != 0) return fail(e, "CPU affinity", "", err, n);
  return Status::kOk;
}

}  // namespace kestrel::rt
