// SerialPort: a termios UART as an FcuLink (also used for the TFmini). Opened raw (cfmakeraw:
// 8N1, no echo, no line discipline processing, no flow control), non-blocking (O_NONBLOCK,
// VMIN = VTIME = 0), at standard rates up to 921600 baud. read()/write() never block: EAGAIN
// is "nothing now". Works on ptys too (tests). No heap.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hal/interfaces/fcu_link.h"

namespace kestrel::hal::linux_hal {

enum class SerialStatus : std::uint8_t { kOk = 0, kBadBaud, kOpenFailed, kConfigFailed };
const char* to_string(SerialStatus s);

class SerialPort final : public FcuLink {
 public:
  SerialPort() = default;
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  static constexpr std::int64_t kBackoffMinNs = 100'000'000;    // first reopen attempt after 0.1 s
  static constexpr std::int64_t kBackoffMaxNs = 2'000'000'000;  // doubling up to one try per 2 s

  SerialStatus open(const char* device, std::uint32_t baud);
  void close();  // and forget the device: no reopening
  // Reopening: an error that means the device went away (EIO, ENXIO, ENODEV, EPIPE: a USB
  // adapter unplugged, a pty hung up) closes the port; from then on read()/write() return
  // kClosed and, with a backoff doubling from kBackoffMinNs to kBackoffMaxNs, try to open the
  // same device path again (non-blocking open, bounded). Counted below.
  std::uint32_t disconnects() const { return disconnects_; }
  std::uint32_t reopen_attempts() const { return reopen_attempts_; }
  std::uint32_t reopens() const { return reopens_; }
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  int last_errno() const { return errno_; }

  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override;
  LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override;

  // Waits until readable or timeout (poll); true if bytes are ready.
  bool wait_readable(int timeout_ms) const;

  // termios speed constant for a baud rate, 0 if unsupported.
  static unsigned speed_for(std::uint32_t baud);

 private:
  SerialStatus open_fd();
  void lost(int err);
  bool try_reopen();
  int fd_ = -1;
  int errno_ = 0;
  char device_[256] = {};
  std::uint32_t baud_ = 0;
  std::int64_t retry_at_ns_ = 0, backoff_ns_ = 0;
  std::uint32_t disconnects_ = 0, reopen_attempts_ = 0, reopens_ = 0;
};

}  // namespace kestrel::hal::linux_hal
