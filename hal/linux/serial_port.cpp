#include "hal/linux/serial_port.h"

#include <cerrno>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

namespace kestrel::hal::linux_hal {

const char* to_string(SerialStatus s) {
  switch (s) {
    case SerialStatus::kOk: return "ok";
    case SerialStatus::kBadBaud: return "unsupported baud rate";
    case SerialStatus::kOpenFailed: return "open failed";
    case SerialStatus::kConfigFailed: return "termios configuration failed";
  }
  return "?";
}

unsigned SerialPort::speed_for(std::uint32_t baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    default: return 0;
  }
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

SerialStatus SerialPort::open(const char* device, std::uint32_t baud) {
  close();
  const unsigned speed = speed_for(baud);
  if (speed == 0) return SerialStatus::kBadBaud;
  const int fd = ::open(device, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    errno_ = errno;
    return SerialStatus::kOpenFailed;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    errno_ = errno;
    ::close(fd);
    return SerialStatus::kConfigFailed;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, static_cast<speed_t>(speed)) != 0 ||
      ::cfsetospeed(&tio, static_cast<speed_t>(speed)) != 0 || ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    errno_ = errno;
    ::close(fd);
    return SerialStatus::kConfigFailed;
  }
  (void)::tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  return SerialStatus::kOk;
}

LinkStatus SerialPort::read(std::uint8_t* buf, std::size_t cap, std::size_t& n) {
  n = 0;
  if (fd_ < 0) return LinkStatus::kClosed;
  for (;;) {
    const ssize_t r = ::read(fd_, buf, cap);
    if (r > 0) {
      n = static_cast<std::size_t>(r);
      return LinkStatus::kOk;
    }
    if (r == 0) return LinkStatus::kOk;  // VMIN=0: nothing there (a pty master hangup reads EIO)
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return LinkStatus::kOk;
    errno_ = errno;
    return errno == EIO ? LinkStatus::kClosed : LinkStatus::kError;
  }
}

LinkStatus SerialPort::write(const std::uint8_t* buf, std::size_t len, std::size_t& n) {
  n = 0;
  if (fd_ < 0) return LinkStatus::kClosed;
  while (n < len) {
    const ssize_t w = ::write(fd_, buf + n, len - n);
    if (w > 0) {
      n += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return n == 0 ? LinkStatus::kWouldBlock : LinkStatus::kOk;
    }
    errno_ = errno;
    return LinkStatus::kError;
  }
  return LinkStatus::kOk;
}

bool SerialPort::wait_readable(int timeout_ms) const {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace kestrel::hal::linux_hal
