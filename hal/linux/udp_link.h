// UdpLink: a ground station over UDP as an FcuLink. Sends every write() as one datagram to the
// peer HOST:PORT (IPv4, numeric or resolved at open) and accepts datagrams from that address
// only (others are dropped and counted): a GCS such as QGroundControl listening on 14550
// answers from that port to Kestrel's source port. Non-blocking socket (read/write never
// block: EAGAIN is "nothing now" / "would block"), bound to an ephemeral local port unless one
// is given. open() resolves and binds (init time); read()/write() do not allocate.
#pragma once
#include <netinet/in.h>

#include <cstddef>
#include <cstdint>

#include "hal/interfaces/fcu_link.h"

namespace kestrel::hal::linux_hal {

enum class UdpStatus : std::uint8_t { kOk = 0, kBadAddress, kSocketFailed, kBindFailed };
const char* to_string(UdpStatus s);

struct UdpStats {
  std::uint64_t rx_datagrams = 0, tx_datagrams = 0;
  std::uint64_t rx_foreign = 0;   // from an address other than the peer: dropped
  std::uint64_t rx_truncated = 0; // larger than the read buffer: dropped
  std::uint64_t tx_errors = 0;    // sendto failed (EAGAIN counts too: the datagram is dropped)
};

class UdpLink final : public FcuLink {
 public:
  UdpLink() = default;
  ~UdpLink() override;
  UdpLink(const UdpLink&) = delete;
  UdpLink& operator=(const UdpLink&) = delete;

  // peer: "HOST:PORT"; local_port 0 = ephemeral.
  UdpStatus open(const char* peer, std::uint16_t local_port = 0);
  void close();
  bool is_open() const { return fd_ >= 0; }
  std::uint16_t local_port() const;
  int last_errno() const { return errno_; }
  const UdpStats& stats() const { return stats_; }

  // One datagram per call (cap must hold it: kMaxDatagram); n = 0 when none is waiting.
  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override;
  // One datagram of len bytes; all or nothing (n = len or 0).
  LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override;

  static constexpr std::size_t kMaxDatagram = 2048;

 private:
  int fd_ = -1;
  int errno_ = 0;
  sockaddr_in peer_{};
  UdpStats stats_{};
};

}  // namespace kestrel::hal::linux_hal
