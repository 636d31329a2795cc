#include "hal/linux/serial_port.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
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
  device_[0] = '\0';
}

SerialStatus SerialPort::open(const char* device, std::uint32_t baud) {
  close();
  if (device == nullptr || std::strlen(device) >= sizeof device_) {
    errno_ = ENAMETOOLONG;
    return SerialStatus::kOpenFailed;
  }
  std::snprintf(device_, sizeof device_, "%s", device);
  baud_ = baud;
  const SerialStatus s = open_fd();
  if (s != SerialStatus::kOk) device_[0] = '\0';  // only a port that once opened is reopened
  return s;
}

namespace {
std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
bool device_gone(int e) { return e == EIO || e == ENXIO || e == ENODEV || e == EPIPE; }
}  // namespace

void SerialPort::lost(int err) {
  errno_ = err;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ++disconnects_;
  backoff_ns_ = kBackoffMinNs;
  retry_at_ns_ = monotonic_ns() + backoff_ns_;
}

bool SerialPort::try_reopen() {
  if (device_[0] == '\0') return false;
  const std::int64_t now = monotonic_ns();
  if (now < retry_at_ns_) return false;
  ++reopen_attempts_;
  if (open_fd() == SerialStatus::kOk) {
    ++reopens_;
    backoff_ns_ = 0;
    return true;
  }
  backoff_ns_ = backoff_ns_ * 2 > kBackoffMaxNs ? kBackoffMaxNs : backoff_ns_ * 2;
  retry_at_ns_ = now + backoff_ns_;
  return false;
}

SerialStatus SerialPort::open_fd() {
  const unsigned speed = speed_for(baud_);
  if (speed == 0) return SerialStatus::kBadBaud;
  const int fd = ::open(device_, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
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
  if (fd_ < 0 && !try_reopen()) return LinkStatus::kClosed;
  for (;;) {
    const ssize_t r = ::read(fd_, buf, cap);
    if (r > 0) {
      n = static_cast<std::size_t>(r);
      return LinkStatus::kOk;
    }
    if (r == 0) {  // nothing there (VMIN=0), or end of file after a hangup (POLLHUP says which)
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
        lost(EIO);
        return LinkStatus::kClosed;
      }
      return LinkStatus::kOk;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return LinkStatus::kOk;
    errno_ = errno;
    if (device_gone(errno)) {
      lost(errno);
      return LinkStatus::kClosed;
    }
    return LinkStatus::kError;
  }
}

LinkStatus SerialPort::write(const std::uint8_t* buf, std::size_t len, std::size_t& n) {
  n = 0;
  if (fd_ < 0 && !try_reopen()) return LinkStatus::kClosed;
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
    if (w < 0 && device_gone(errno)) {
      lost(errno);
      return LinkStatus::kClosed;
    }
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
