// Simulated UART between Kestrel and the simulated FCU (hal/sim): two byte queues, one per
// direction, each byte stamped with its delivery time (write time + latency, serialized at the
// baud rate: 10 bits per byte). Fault injection per direction: byte loss and single-bit
// corruption with configurable probabilities (seeded), counted. SimUartEnd implements
// hal::FcuLink for either end, so Kestrel's FcuProtocol and the simulated FCU both talk through
// the same FcuLink interface as on the board. Time comes from an rt::Clock (the sim clock).
// Capacity: kQueueBytes bytes in flight per direction; a write beyond it takes what fits and
// counts the rest as overflow (kWouldBlock when nothing fits). No heap.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/interfaces/fcu_link.h"
#include "hal/sim/sim_rng.h"
#include "rtos_shim/clock/clock.h"

namespace kestrel::hal::sim {

struct UartFaults {
  double loss_prob = 0;     // per byte
  double corrupt_prob = 0;  // per byte: one random bit flipped
};

struct UartStats {
  std::uint64_t written = 0;    // bytes accepted by write()
  std::uint64_t delivered = 0;  // bytes handed to read()
  std::uint64_t lost = 0;       // dropped by fault injection
  std::uint64_t corrupted = 0;  // bit-flipped by fault injection
  std::uint64_t overflow = 0;   // refused: queue full
};

class SimUartQueue {
 public:
  static constexpr std::size_t kQueueBytes = 16384;
  void configure(std::int64_t latency_ns, std::uint32_t baud, std::uint64_t seed, std::uint64_t stream);
  void set_faults(const UartFaults& f) { faults_ = f; }
  const UartFaults& faults() const { return faults_; }
  std::size_t write(const std::uint8_t* buf, std::size_t len, std::int64_t now_ns);
  std::size_t read(std::uint8_t* buf, std::size_t cap, std::int64_t now_ns);
  std::size_t in_flight() const { return count_; }
  const UartStats& stats() const { return stats_; }

 private:
  std::array<std::uint8_t, kQueueBytes> bytes_{};
  std::array<std::int64_t, kQueueBytes> due_{};
  std::size_t head_ = 0, count_ = 0;
  std::int64_t latency_ns_ = 0;
  std::int64_t byte_ns_ = 0;  // 0: unlimited rate
  std::int64_t last_due_ = 0;
  UartFaults faults_{};
  UartStats stats_{};
  SimRng rng_;
};

class SimUart;

class SimUartEnd final : public FcuLink {
 public:
  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override;
  LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override;

 private:
  friend class SimUart;
  SimUartQueue* rx_ = nullptr;
  SimUartQueue* tx_ = nullptr;
  const rt::Clock* clock_ = nullptr;
  bool* closed_ = nullptr;
};

class SimUart {
 public:
  // latency and baud apply to both directions; baud 0 = no rate limit.
  void init(const rt::Clock& clock, std::int64_t latency_ns, std::uint32_t baud, std::uint64_t seed);
  SimUartEnd& companion() { return companion_; }  // Kestrel's end
  SimUartEnd& fcu() { return fcu_; }              // the simulated FCU's end
  SimUartQueue& to_fcu() { return to_fcu_; }
  SimUartQueue& to_companion() { return to_companion_; }
  void set_closed(bool c) { closed_ = c; }  // both ends read/write kClosed (cable unplugged)

 private:
  SimUartQueue to_fcu_, to_companion_;
  SimUartEnd companion_, fcu_;
  bool closed_ = false;
};

}  // namespace kestrel::hal::sim
