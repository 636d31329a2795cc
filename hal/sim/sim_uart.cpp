#include "hal/sim/sim_uart.h"

#include <algorithm>

namespace kestrel::hal::sim {

void SimUartQueue::configure(std::int64_t latency_ns, std::uint32_t baud, std::uint64_t seed, std::uint64_t stream) {
  latency_ns_ = std::max<std::int64_t>(0, latency_ns);
  byte_ns_ = baud > 0 ? static_cast<std::int64_t>(10'000'000'000LL / baud) : 0;
  rng_.reseed(seed, stream);
  head_ = count_ = 0;
  last_due_ = 0;
  stats_ = UartStats{};
}

std::size_t SimUartQueue::write(const std::uint8_t* buf, std::size_t len, std::int64_t now_ns) {
  std::size_t taken = 0;
  for (; taken < len; ++taken) {
    if (count_ == kQueueBytes) {
      stats_.overflow += len - taken;
      break;
    }
    ++stats_.written;
    std::uint8_t b = buf[taken];
    // Serialization: a byte leaves the wire byte_ns after the previous one.
    const std::int64_t start = std::max(now_ns, last_due_ - latency_ns_);
    const std::int64_t due = start + byte_ns_ + latency_ns_;
    last_due_ = due;
    if (faults_.loss_prob > 0 && rng_.chance(faults_.loss_prob)) {
      ++stats_.lost;
      continue;
    }
    if (faults_.corrupt_prob > 0 && rng_.chance(faults_.corrupt_prob)) {
      b = static_cast<std::uint8_t>(b ^ (1u << rng_.below(8)));
      ++stats_.corrupted;
    }
    const std::size_t tail = (head_ + count_) % kQueueBytes;
    bytes_[tail] = b;
    due_[tail] = due;
    ++count_;
  }
  return taken;
}

std::size_t SimUartQueue::read(std::uint8_t* buf, std::size_t cap, std::int64_t now_ns) {
  std::size_t n = 0;
  while (n < cap && count_ > 0 && due_[head_] <= now_ns) {
    buf[n++] = bytes_[head_];
    head_ = (head_ + 1) % kQueueBytes;
    --count_;
  }
  stats_.delivered += n;
  return n;
}

LinkStatus SimUartEnd::read(std::uint8_t* buf, std::size_t cap, std::size_t& n) {
  n = 0;
  if (rx_ == nullptr || clock_ == nullptr) return LinkStatus::kError;
  if (*closed_) return LinkStatus::kClosed;
  if (buf == nullptr) return cap == 0 ? LinkStatus::kOk : LinkStatus::kError;
  n = rx_->read(buf, cap, clock_->now_ns());
  return LinkStatus::kOk;
}

LinkStatus SimUartEnd::write(const std::uint8_t* buf, std::size_t len, std::size_t& n) {
  n = 0;
  if (tx_ == nullptr || clock_ == nullptr) return LinkStatus::kError;
  if (*closed_) return LinkStatus::kClosed;
  if (buf == nullptr) return len == 0 ? LinkStatus::kOk : LinkStatus::kError;
  n = tx_->write(buf, len, clock_->now_ns());
  return (n == 0 && len > 0) ? LinkStatus::kWouldBlock : LinkStatus::kOk;
}

void SimUart::init(const rt::Clock& clock, std::int64_t latency_ns, std::uint32_t baud, std::uint64_t seed) {
  to_fcu_.configure(latency_ns, baud, seed, 401);
  to_companion_.configure(latency_ns, baud, seed, 402);
  companion_.rx_ = &to_companion_;
  companion_.tx_ = &to_fcu_;
  fcu_.rx_ = &to_fcu_;
  fcu_.tx_ = &to_companion_;
  companion_.clock_ = fcu_.clock_ = &clock;
  companion_.closed_ = fcu_.closed_ = &closed_;
  closed_ = false;
}

}  // namespace kestrel::hal::sim
