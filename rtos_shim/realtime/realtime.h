// Linux real-time setup for the board: SCHED_FIFO priority, mlockall, CPU affinity.
// Each returns a Status and writes a human-readable reason into err (never throws), so the
// app can say "SCHED_FIFO refused: needs CAP_SYS_NICE or root (run as root or set rtprio in
// /etc/security/limits.conf)" and go on without it when the config allows.
#pragma once
#include <cstddef>

#include "rtos_shim/containers/status.h"

namespace kestrel::rt {

Status set_fifo_priority(int priority, char* err, std::size_t err_len);
Status lock_memory(char* err, std::size_t err_len);
Status set_cpu_affinity(int cpu, char* err, std::size_t err_len);

}  // namespace kestrel::rt
