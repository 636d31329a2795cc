#include "hal/linux/sd_notify.h"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>

#include <unistd.h>

namespace kestrel::hal::linux_hal {

const char* to_string(NotifyStatus s) {
  switch (s) {
    case NotifyStatus::kOk: return "ok";
    case NotifyStatus::kDisabled: return "disabled (no NOTIFY_SOCKET)";
    case NotifyStatus::kWouldBlock: return "receiver busy, message dropped";
    case NotifyStatus::kBadAddress: return "bad NOTIFY_SOCKET address";
    case NotifyStatus::kSocketFailed: return "socket() failed";
    case NotifyStatus::kSendFailed: return "sendto() failed";
  }
  return "?";
}

SdNotifier::~SdNotifier() { close(); }

void SdNotifier::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  addr_len_ = 0;
}

NotifyStatus SdNotifier::open(const char* address) {
  close();
  if (address == nullptr || address[0] == '\0') return NotifyStatus::kDisabled;
  const std::size_t n = std::strlen(address);
  if (address[0] != '/' && address[0] != '@') return NotifyStatus::kBadAddress;
  if (n >= sizeof addr_.sun_path) return NotifyStatus::kBadAddress;
  std::memset(&addr_, 0, sizeof addr_);
  addr_.sun_family = AF_UNIX;
  std::memcpy(addr_.sun_path, address, n);
  // Abstract namespace: a leading NUL, and the length counts exactly the name's bytes.
  if (address[0] == '@') addr_.sun_path[0] = '\0';
  addr_len_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n + (address[0] == '@' ? 0 : 1));
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) {
    addr_len_ = 0;
    return NotifyStatus::kSocketFailed;
  }
  return NotifyStatus::kOk;
}

NotifyStatus SdNotifier::open_from_env() { return open(std::getenv("NOTIFY_SOCKET")); }

NotifyStatus SdNotifier::send(const char* msg, std::size_t len) {
  if (fd_ < 0) return NotifyStatus::kDisabled;
  const ssize_t r = ::sendto(fd_, msg, len, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr_), addr_len_);
  if (r == static_cast<ssize_t>(len)) {
    ++sent_;
    return NotifyStatus::kOk;
  }
  ++dropped_;
  return (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) ? NotifyStatus::kWouldBlock : NotifyStatus::kSendFailed;
}

NotifyStatus SdNotifier::send(const char* msg) { return send(msg, std::strlen(msg)); }

}  // namespace kestrel::hal::linux_hal
