// ServiceNotifier: the firmware's side of systemd's service protocol. ready() after init,
// stopping() at shutdown, and on_health() as AppHal::on_health: while the loop makes progress
// (HealthReport::progressed) each report sends "WATCHDOG=1" with a STATUS= line naming the
// follow state; a report without progress sends the STATUS line alone, so systemd's watchdog
// (WatchdogSec= in kestrel.service) expires and the service is restarted. All sends are
// non-blocking datagrams (hal/linux/sd_notify.h); without $NOTIFY_SOCKET nothing is sent.
#pragma once
#include <cstddef>

#include "app/core/application.h"
#include "hal/linux/sd_notify.h"

namespace kestrel::app {

class ServiceNotifier {
 public:
  hal::linux_hal::NotifyStatus open(const char* address) { return n_.open(address); }
  hal::linux_hal::NotifyStatus open_from_env() { return n_.open_from_env(); }
  bool enabled() const { return n_.enabled(); }

  void ready();
  void stopping();
  void report(const HealthReport& r);
  // AppHal::on_health with hook_ctx = this.
  static void on_health(void* ctx, const HealthReport& r) { static_cast<ServiceNotifier*>(ctx)->report(r); }

  // The datagram report() sends for r (also for tests): returns its length.
  static std::size_t format(const HealthReport& r, char* buf, std::size_t cap);

  const hal::linux_hal::SdNotifier& socket() const { return n_; }

 private:
  hal::linux_hal::SdNotifier n_;
};

}  // namespace kestrel::app
