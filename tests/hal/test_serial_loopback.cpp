// Serial loopback through a pty pair at 921600 baud: 10 000 MAVLink frames (5 000 each way
// through SerialPort::write and SerialPort::read) with random byte drops and bit flips. Every
// intact frame must be decoded, in order, and nothing else.
#include <catch2/catch.hpp>

#include <cstdlib>

#include <cerrno>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <vector>

#include "hal/linux/serial_port.h"
#include "hal/mavlink/frame.h"
#include "hal/mavlink/messages.h"
#include "hal/mavlink/parser.h"

using namespace kestrel::hal;
using namespace kestrel::hal::mavlink;
using Bytes = std::vector<std::uint8_t>;

namespace {

struct Stream {
  Bytes bytes;                // what goes on the wire
  std::vector<Bytes> intact;  // frames that must come out
  int damaged = 0;
};

Stream make_stream(std::mt19937& rng, int frames) {
  Stream s;
  LinkEncoder enc(1, 1);
  std::uniform_real_distribution<float> u(-500.f, 500.f);
  std::uint8_t buf[kMaxFrameLen];
  for (int i = 0; i < frames; ++i) {
    std::size_t n = 0;
    switch (rng() % 4) {
      case 0: {
        AttitudeQuaternion q;
        q.time_boot_ms = static_cast<std::uint32_t>(i);
        q.q1 = u(rng);
        q.q2 = u(rng);
        q.rollspeed = u(rng);
        n = enc.encode(q, buf, sizeof buf);
        break;
      }
      case 1: {
        DistanceSensor d;
        d.current_distance = static_cast<std::uint16_t>(rng());
        d.signal_quality = static_cast<std::uint8_t>(rng());
        n = enc.encode(d, buf, sizeof buf);
        break;
      }
      case 2: {
        Heartbeat h;
        h.custom_mode = rng();
        h.type = 2;
        n = enc.encode(h, buf, sizeof buf);
        break;
      }
      default: {
        HighresImu m;
        m.time_usec = (static_cast<std::uint64_t>(rng()) << 32) | rng();
        m.xacc = u(rng);
        m.temperature = u(rng);
        m.fields_updated = static_cast<std::uint16_t>(rng());
        n = enc.encode(m, buf, sizeof buf);
        break;
      }
    }
    Bytes f(buf, buf + n);
    const unsigned dmg = rng() % 20;
    if (dmg == 0) {  // drop a byte
      f.erase(f.begin() + static_cast<long>(rng() % f.size()));
      ++s.damaged;
    } else if (dmg == 1) {  // flip a bit
      f[rng() % f.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      ++s.damaged;
    } else {
      s.intact.push_back(f);
    }
    s.bytes.insert(s.bytes.end(), f.begin(), f.end());
  }
  return s;
}

// Pumps `s` from `write_fn` to `read_fn` (both non-blocking) and returns the decoded frames.
template <typename W, typename R>
std::vector<Bytes> pump(const Stream& s, W&& write_fn, R&& read_fn, Parser& p) {
  std::vector<Bytes> got;
  std::size_t sent = 0;
  std::uint8_t rx[4096];
  const auto t0 = std::chrono::steady_clock::now();
  int idle = 0;
  while (idle < 50 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(8)) {
    bool moved = false;
    if (sent < s.bytes.size()) {
      const std::size_t w = write_fn(s.bytes.data() + sent, s.bytes.size() - sent);
      sent += w;
      moved |= w > 0;
    }
    const std::size_t n = read_fn(rx, sizeof rx);
    if (n > 0) {
      moved = true;
      p.parse(rx, n, [&](const Frame& f) { got.emplace_back(f.raw.data(), f.raw.data() + f.raw_len); });
    }
    if (!moved && sent == s.bytes.size()) {
      ++idle;
      usleep(1000);
    } else {
      idle = 0;
    }
  }
  REQUIRE(sent == s.bytes.size());
  return got;
}

// Every intact frame arrives, in order, except those the parser reports as lying inside a
// frame of an unknown msgid (a fake header found inside a damaged frame: that payload is not
// rescanned, so that a frame hidden in it is never delivered).
void check_delivered(const std::vector<Bytes>& got, const Stream& s, const Parser& p) {
  INFO("intact " << s.intact.size() << " delivered " << got.size() << " nested " << p.stats().nested);
  REQUIRE(got.size() + p.stats().nested >= s.intact.size());
  REQUIRE(p.stats().nested * 100 <= s.intact.size());  // < 1 % with 10 % of the frames damaged
  std::size_t j = 0;
  for (const Bytes& f : got) {
    while (j < s.intact.size() && s.intact[j] != f) ++j;
    REQUIRE(j < s.intact.size());
    ++j;
  }
}

}  // namespace

TEST_CASE("10 000 damaged/intact frames through a pty at 921600 baud", "[serial][pty]") {
  int master = -1, slave = -1;
  char name[128] = {};
  REQUIRE(openpty(&master, &slave, name, nullptr, nullptr) == 0);
  REQUIRE(fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK) == 0);
  linux_hal::SerialPort port;
  REQUIRE(port.open(name, 921600) == linux_hal::SerialStatus::kOk);
  termios tio{};
  REQUIRE(tcgetattr(port.fd(), &tio) == 0);
  if (std::getenv("KESTREL_UNDER_EMULATOR") != nullptr && cfgetospeed(&tio) == 0) {
    WARN("qemu-user does not emulate the termios baud read-back; checked on the native run");
  } else {
    REQUIRE(cfgetospeed(&tio) == B921600);
  }
  REQUIRE((tio.c_lflag & ICANON) == 0);
  REQUIRE((tio.c_lflag & ECHO) == 0);
  REQUIRE(port.open(name, 12345) == linux_hal::SerialStatus::kBadBaud);
  REQUIRE(port.open(name, 921600) == linux_hal::SerialStatus::kOk);

  std::mt19937 rng(921600);
  auto raw_write = [&](const std::uint8_t* p, std::size_t n) -> std::size_t {
    const ssize_t w = ::write(master, p, n > 512 ? 512 : n);
    return w > 0 ? static_cast<std::size_t>(w) : 0;
  };
  auto raw_read = [&](std::uint8_t* p, std::size_t n) -> std::size_t {
    const ssize_t r = ::read(master, p, n);
    return r > 0 ? static_cast<std::size_t>(r) : 0;
  };
  auto port_write = [&](const std::uint8_t* p, std::size_t n) -> std::size_t {
    std::size_t w = 0;
    const LinkStatus st = port.write(p, n > 512 ? 512 : n, w);
    REQUIRE((st == LinkStatus::kOk || st == LinkStatus::kWouldBlock));
    return w;
  };
  auto port_read = [&](std::uint8_t* p, std::size_t n) -> std::size_t {
    std::size_t r = 0;
    REQUIRE(port.read(p, n, r) == LinkStatus::kOk);
    return r;
  };

  // FCU -> Kestrel: written on the master, read through SerialPort.
  const Stream in = make_stream(rng, 5000);
  Parser p_in;
  const auto got_in = pump(in, raw_write, port_read, p_in);
  REQUIRE(in.damaged > 300);
  check_delivered(got_in, in, p_in);

  // Kestrel -> FCU: written through SerialPort, read on the master.
  const Stream out = make_stream(rng, 5000);
  Parser p_out;
  const auto got_out = pump(out, port_write, raw_read, p_out);
  check_delivered(got_out, out, p_out);
  REQUIRE(p_out.stats().good == got_out.size());

  port.close();
  ::close(slave);
  ::close(master);
}

TEST_CASE("A serial port that fails with EIO (adapter unplugged) is reopened with backoff", "[serial][pty]") {
  // The device path is a symlink to a pty slave: unplugging closes the master (the slave reads
  // EIO), plugging back in makes a new pty and points the same path at it.
  char dir[] = "/tmp/kestrel_serial_XXXXXX";
  REQUIRE(mkdtemp(dir) != nullptr);
  const std::string dev = std::string(dir) + "/ttyFCU";
  auto plug = [&](int& master) {
    int slave = -1;
    char name[128] = {};
    REQUIRE(openpty(&master, &slave, name, nullptr, nullptr) == 0);
    ::close(slave);  // the port opens the path itself
    (void)::unlink(dev.c_str());
    REQUIRE(::symlink(name, dev.c_str()) == 0);
  };
  int master = -1;
  plug(master);
  linux_hal::SerialPort port;
  REQUIRE(port.open(dev.c_str(), 115200) == linux_hal::SerialStatus::kOk);
  auto read_some = [&](std::size_t want, int tries) {
    std::uint8_t b[64];
    std::size_t got = 0;
    for (int i = 0; i < tries && got < want; ++i) {
      std::size_t n = 0;
      (void)port.read(b, sizeof b, n);
      got += n;
      usleep(10000);
    }
    return got;
  };
  REQUIRE(::write(master, "hello", 5) == 5);
  REQUIRE(read_some(5, 100) == 5);
  ::close(master);  // unplugged
  std::uint8_t b[16];
  std::size_t n = 0;
  LinkStatus st = LinkStatus::kOk;
  for (int i = 0; i < 50 && st != LinkStatus::kClosed; ++i) {
    st = port.read(b, sizeof b, n);
    usleep(2000);
  }
  REQUIRE(st == LinkStatus::kClosed);
  REQUIRE(port.disconnects() == 1);
  REQUIRE_FALSE(port.is_open());
  // Still unplugged: attempts fail and back off (at most one per 0.1 .. 2 s, doubling).
  for (int i = 0; i < 40; ++i) {
    (void)port.read(b, sizeof b, n);
    usleep(10000);
  }
  REQUIRE(port.reopens() == 0);
  REQUIRE(port.reopen_attempts() >= 1);
  REQUIRE(port.reopen_attempts() <= 3);  // 0.4 s: tries at 0.1, 0.3 s
  plug(master);  // plugged back in
  for (int i = 0; i < 300 && !port.is_open(); ++i) {
    (void)port.read(b, sizeof b, n);
    usleep(10000);
  }
  REQUIRE(port.is_open());
  REQUIRE(port.reopens() == 1);
  REQUIRE(::write(master, "again", 5) == 5);
  REQUIRE(read_some(5, 100) == 5);
  std::size_t w = 0;
  REQUIRE(port.write(reinterpret_cast<const std::uint8_t*>("up"), 2, w) == LinkStatus::kOk);
  REQUIRE(w == 2);
  port.close();
  ::close(master);
  (void)::unlink(dev.c_str());
  (void)::rmdir(dir);
}
