// UdpLink on loopback: datagrams to and from the configured peer only (a stranger's are
// dropped and counted), one datagram per read/write, never blocking, bad addresses refused
// with a status, and no heap allocation in read/write.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <string>

#include "hal/linux/udp_link.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::hal;
using namespace kestrel::hal::linux_hal;

namespace {
struct Peer {  // a plain UDP socket playing the ground station
  int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  sockaddr_in addr{};
  Peer() {
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
    socklen_t len = sizeof addr;
    REQUIRE(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0);
  }
  ~Peer() { ::close(fd); }
  std::string host_port() const { return "127.0.0.1:" + std::to_string(ntohs(addr.sin_port)); }
  void send_to(std::uint16_t port, const char* s) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    to.sin_port = htons(port);
    REQUIRE(::sendto(fd, s, std::strlen(s), 0, reinterpret_cast<sockaddr*>(&to), sizeof to) ==
            static_cast<ssize_t>(std::strlen(s)));
  }
  std::string recv() const {
    char b[2048];
    for (int i = 0; i < 200; ++i) {
      const ssize_t r = ::recv(fd, b, sizeof b, 0);
      if (r >= 0) return std::string(b, static_cast<std::size_t>(r));
      ::usleep(1000);
    }
    return "";
  }
};

}  // namespace

TEST_CASE("UdpLink talks to its peer only, one datagram at a time, without blocking", "[hal][udp]") {
  Peer gcs, stranger;
  UdpLink link;
  REQUIRE(link.open(gcs.host_port().c_str()) == UdpStatus::kOk);
  REQUIRE(link.local_port() != 0);
  std::uint8_t b[UdpLink::kMaxDatagram];
  std::size_t n = 99;
  REQUIRE(link.read(b, sizeof b, n) == LinkStatus::kOk);  // nothing there: returns at once
  REQUIRE(n == 0);
  // Kestrel -> GCS.
  const char* hello = "kestrel";
  std::size_t w = 0;
  REQUIRE(link.write(reinterpret_cast<const std::uint8_t*>(hello), 7, w) == LinkStatus::kOk);
  REQUIRE(w == 7);
  REQUIRE(gcs.recv() == "kestrel");
  // A stranger's datagram is dropped; the GCS's two datagrams arrive one per read.
  stranger.send_to(link.local_port(), "spoofed");
  gcs.send_to(link.local_port(), "one");
  gcs.send_to(link.local_port(), "two");
  std::size_t got[2] = {0, 0};
  std::uint8_t d[2][UdpLink::kMaxDatagram];
  std::uint64_t allocs = 0;
  {
    kestrel::test::AllocGuard guard;
    for (int k = 0; k < 2; ++k) {
      for (int i = 0; i < 200 && got[k] == 0; ++i) {
        if (link.read(d[k], sizeof d[k], got[k]) != LinkStatus::kOk) break;
        if (got[k] == 0) ::usleep(1000);
      }
    }
    allocs = guard.count();
  }
  REQUIRE(allocs == 0);
  REQUIRE(std::string(reinterpret_cast<char*>(d[0]), got[0]) == "one");
  REQUIRE(std::string(reinterpret_cast<char*>(d[1]), got[1]) == "two");
  REQUIRE(link.stats().rx_foreign == 1);
  REQUIRE(link.stats().rx_datagrams == 2);
}

TEST_CASE("UdpLink refuses what is not HOST:PORT", "[hal][udp]") {
  UdpLink link;
  for (const char* bad : {"", "localhost", ":14550", "127.0.0.1:", "127.0.0.1:0", "127.0.0.1:70000", "127.0.0.1:14x"})
    REQUIRE(link.open(bad) == UdpStatus::kBadAddress);
  REQUIRE_FALSE(link.is_open());
  std::size_t n = 0;
  std::uint8_t b[4];
  REQUIRE(link.read(b, sizeof b, n) == LinkStatus::kClosed);
}
