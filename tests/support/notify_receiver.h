// A bound AF_UNIX datagram socket standing in for systemd's notify socket (tests of the
// sd_notify protocol: hal/linux/sd_notify.h, app/service). Abstract when asked.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>

namespace kestrel::test {

// A bound datagram socket (systemd's end). Abstract when the name starts with '@'.
struct NotifyReceiver {
  int fd = -1;
  std::string dir, address;
  explicit NotifyReceiver(bool abstract) {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    socklen_t len;
    if (abstract) {
      address = "@kestrel-notify-test-" + std::to_string(::getpid());
      std::memcpy(a.sun_path, address.data(), address.size());
      a.sun_path[0] = '\0';
      len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address.size());
    } else {
      char tmpl[] = "/tmp/kestrel-notify-XXXXXX";
      REQUIRE(::mkdtemp(tmpl) != nullptr);
      dir = tmpl;
      address = dir + "/notify";
      std::memcpy(a.sun_path, address.c_str(), address.size() + 1);
      len = static_cast<socklen_t>(sizeof a);
    }
    REQUIRE(fd >= 0);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), len) == 0);
  }
  ~NotifyReceiver() {
    ::close(fd);
    if (!dir.empty()) {
      ::unlink(address.c_str());
      ::rmdir(dir.c_str());
    }
  }
  // The next datagram, or "" if none is queued.
  std::string take() {
    char buf[512];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }
};


}  // namespace kestrel::test
