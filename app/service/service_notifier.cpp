#include "app/service/service_notifier.h"

#include <cstdio>

#include "algo/control/setpoint.h"

namespace kestrel::app {

void ServiceNotifier::ready() { (void)n_.send("READY=1\nSTATUS=Kestrel: running"); }

void ServiceNotifier::stopping() { (void)n_.send("STOPPING=1\nSTATUS=Kestrel: stopping"); }

std::size_t ServiceNotifier::format(const HealthReport& r, char* buf, std::size_t cap) {
  if (cap == 0) return 0;
  const int n = r.progressed
                    ? std::snprintf(buf, cap, "WATCHDOG=1\nSTATUS=Kestrel: %s (%s), %llu frames", algo::to_string(r.state),
                                    algo::to_string(r.reason), static_cast<unsigned long long>(r.frames))
                    : std::snprintf(buf, cap, "STATUS=Kestrel: loop stalled (vision or control task not running), %s",
                                    algo::to_string(r.state));
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < cap ? static_cast<std::size_t>(n) : cap - 1;
}

void ServiceNotifier::report(const HealthReport& r) {
  char buf[160];
  const std::size_t n = format(r, buf, sizeof buf);
  if (n > 0) (void)n_.send(buf, n);
}

}  // namespace kestrel::app
