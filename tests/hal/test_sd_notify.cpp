// SdNotifier against a real AF_UNIX datagram socket standing in for systemd's notify socket.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "hal/linux/sd_notify.h"
#include "tests/support/notify_receiver.h"

using kestrel::hal::linux_hal::NotifyStatus;
using kestrel::hal::linux_hal::SdNotifier;

using Receiver = kestrel::test::NotifyReceiver;


TEST_CASE("sd_notify: READY, WATCHDOG and STATUS arrive as datagrams on a path socket") {
  Receiver rx(false);
  SdNotifier n;
  REQUIRE(n.open(rx.address.c_str()) == NotifyStatus::kOk);
  REQUIRE(n.enabled());
  REQUIRE(n.send("READY=1") == NotifyStatus::kOk);
  REQUIRE(n.send("WATCHDOG=1\nSTATUS=follow (following)") == NotifyStatus::kOk);
  CHECK(rx.take() == "READY=1");
  CHECK(rx.take() == "WATCHDOG=1\nSTATUS=follow (following)");
  CHECK(rx.take().empty());
  CHECK(n.sent() == 2);
}

TEST_CASE("sd_notify: an abstract-namespace NOTIFY_SOCKET (@name) is reached") {
  Receiver rx(true);
  ::setenv("NOTIFY_SOCKET", rx.address.c_str(), 1);
  SdNotifier n;
  REQUIRE(n.open_from_env() == NotifyStatus::kOk);
  ::unsetenv("NOTIFY_SOCKET");
  REQUIRE(n.send("WATCHDOG=1") == NotifyStatus::kOk);
  CHECK(rx.take() == "WATCHDOG=1");
}

TEST_CASE("sd_notify: without NOTIFY_SOCKET the notifier is disabled and sends nothing") {
  ::unsetenv("NOTIFY_SOCKET");
  SdNotifier n;
  CHECK(n.open_from_env() == NotifyStatus::kDisabled);
  CHECK_FALSE(n.enabled());
  CHECK(n.send("READY=1") == NotifyStatus::kDisabled);
  CHECK(n.open("relative/path") == NotifyStatus::kBadAddress);
  CHECK(n.open(("/" + std::string(200, 'x')).c_str()) == NotifyStatus::kBadAddress);
  CHECK_FALSE(n.enabled());
}

TEST_CASE("sd_notify: a full or vanished receiver never blocks the sender") {
  Receiver rx(false);
  const int small = 4096;
  REQUIRE(::setsockopt(rx.fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small) == 0);
  SdNotifier n;
  REQUIRE(n.open(rx.address.c_str()) == NotifyStatus::kOk);
  // Nobody reads: the queue fills, then every send is refused at once.
  const auto t0 = std::chrono::steady_clock::now();
  int would_block = 0;
  for (int i = 0; i < 5000; ++i)
    if (n.send("WATCHDOG=1\nSTATUS=follow (following) -- padding to fill the queue sooner") == NotifyStatus::kWouldBlock)
      ++would_block;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(would_block > 0);
  CHECK(n.dropped() == static_cast<std::uint64_t>(would_block));
  CHECK(s < 2.0);
  // The socket file removed (systemd gone): an error status, no signal, no wait.
  ::unlink(rx.address.c_str());
  const NotifyStatus st = n.send("WATCHDOG=1");
  CHECK(st == NotifyStatus::kSendFailed);
}
