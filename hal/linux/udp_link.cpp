#include "hal/linux/udp_link.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace kestrel::hal::linux_hal {

const char* to_string(UdpStatus s) {
  switch (s) {
    case UdpStatus::kOk: return "ok";
    case UdpStatus::kBadAddress: return "not HOST:PORT, or the host does not resolve to IPv4";
    case UdpStatus::kSocketFailed: return "socket() failed";
    case UdpStatus::kBindFailed: return "bind() failed";
  }
  return "?";
}

UdpLink::~UdpLink() { close(); }

void UdpLink::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

UdpStatus UdpLink::open(const char* peer, std::uint16_t local_port) {
  close();
  if (peer == nullptr) return UdpStatus::kBadAddress;
  const char* colon = std::strrchr(peer, ':');
  if (colon == nullptr || colon == peer || colon - peer >= 256) return UdpStatus::kBadAddress;
  char host[256];
  std::memcpy(host, peer, static_cast<std::size_t>(colon - peer));
  host[colon - peer] = '\0';
  char* end = nullptr;
  const long port = std::strtol(colon + 1, &end, 10);
  if (end == colon + 1 || *end != '\0' || port < 1 || port > 65535) return UdpStatus::kBadAddress;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  if (::getaddrinfo(host, nullptr, &hints, &res) != 0 || res == nullptr) return UdpStatus::kBadAddress;
  std::memcpy(&peer_, res->ai_addr, sizeof peer_);
  ::freeaddrinfo(res);
  peer_.sin_port = htons(static_cast<std::uint16_t>(port));
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    errno_ = errno;
    return UdpStatus::kSocketFailed;
  }
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_ANY);
  local.sin_port = htons(local_port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    errno_ = errno;
    close();
    return UdpStatus::kBindFailed;
  }
  return UdpStatus::kOk;
}

std::uint16_t UdpLink::local_port() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  return ntohs(a.sin_port);
}

LinkStatus UdpLink::read(std::uint8_t* buf, std::size_t cap, std::size_t& n) {
  n = 0;
  if (fd_ < 0) return LinkStatus::kClosed;
  for (int guard = 0; guard < 64; ++guard) {  // skip foreign / oversize datagrams, bounded
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t r = ::recvfrom(fd_, buf, cap, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &len);
    if (r < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return LinkStatus::kOk;
      errno_ = errno;
      // ICMP port unreachable (the GCS is not listening yet) surfaces as ECONNREFUSED: not fatal.
      return errno == ECONNREFUSED ? LinkStatus::kOk : LinkStatus::kError;
    }
    if (from.sin_addr.s_addr != peer_.sin_addr.s_addr || from.sin_port != peer_.sin_port) {
      ++stats_.rx_foreign;
      continue;
    }
    if (static_cast<std::size_t>(r) > cap) {
      ++stats_.rx_truncated;
      continue;
    }
    ++stats_.rx_datagrams;
    n = static_cast<std::size_t>(r);
    return LinkStatus::kOk;
  }
  return LinkStatus::kOk;
}

LinkStatus UdpLink::write(const std::uint8_t* buf, std::size_t len, std::size_t& n) {
  n = 0;
  if (fd_ < 0) return LinkStatus::kClosed;
  if (len == 0) return LinkStatus::kOk;
  const ssize_t w = ::sendto(fd_, buf, len, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&peer_),
                             sizeof peer_);
  if (w < 0) {
    errno_ = errno;
    ++stats_.tx_errors;
    return (errno == EAGAIN || errno == EWOULDBLOCK || errno == ECONNREFUSED) ? LinkStatus::kWouldBlock
                                                                             : LinkStatus::kError;
  }
  ++stats_.tx_datagrams;
  n = static_cast<std::size_t>(w);
  return LinkStatus::kOk;
}

}  // namespace kestrel::hal::linux_hal
