// SdNotifier: systemd's service notification protocol (sd_notify(3)) without libsystemd. Each
// message ("READY=1", "WATCHDOG=1", "STATUS=...", newline-separated) is one datagram to the
// AF_UNIX socket named by $NOTIFY_SOCKET: a filesystem path, or "@name" for the abstract
// namespace. The socket is non-blocking and every send uses MSG_DONTWAIT, so a full or absent
// receiver costs one failed syscall, never a wait: safe to call from a loop task. No heap.
// Without $NOTIFY_SOCKET (run by hand, not by systemd) the notifier is disabled and send()
// does nothing.
#pragma once
#include <cstddef>
#include <cstdint>

#include <sys/socket.h>
#include <sys/un.h>

namespace kestrel::hal::linux_hal {

enum class NotifyStatus : std::uint8_t { kOk = 0, kDisabled, kWouldBlock, kBadAddress, kSocketFailed, kSendFailed };
const char* to_string(NotifyStatus s);

class SdNotifier {
 public:
  SdNotifier() = default;
  ~SdNotifier();
  SdNotifier(const SdNotifier&) = delete;
  SdNotifier& operator=(const SdNotifier&) = delete;

  // Opens a datagram socket for the address (a path or "@abstract"); null or "" disables the
  // notifier (kDisabled, not an error). A path longer than sockaddr_un holds is kBadAddress.
  NotifyStatus open(const char* address);
  // open(getenv("NOTIFY_SOCKET")).
  NotifyStatus open_from_env();
  void close();
  bool enabled() const { return fd_ >= 0; }

  // One datagram; kWouldBlock when the receiver's queue is full (the message is dropped).
  NotifyStatus send(const char* msg, std::size_t len);
  NotifyStatus send(const char* msg);

  std::uint64_t sent() const { return sent_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  int fd_ = -1;
  sockaddr_un addr_{};
  socklen_t addr_len_ = 0;
  std::uint64_t sent_ = 0, dropped_ = 0;
};

}  // namespace kestrel::hal::linux_hal
