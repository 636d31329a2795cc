// Maps the autopilot's sample times (ATTITUDE_QUATERNION/LOCAL_POSITION_NED/DISTANCE_SENSOR
// time_boot_ms, HIGHRES_IMU time_usec) onto Kestrel's clock, so that an attitude sample is
// stamped with the time it describes and not with the time its bytes were read. The reception
// time includes the UART latency, the serialization of the frame and up to one fcu_rx period
// (8.3 ms at 120 Hz) of polling delay, several milliseconds in all: with the vehicle pitching
// fast, a late attitude gives the de-rotated line of sight of the target an error that follows
// the pitch rate.
//
// Estimator: offset = t_rx - t_fcu per sample; the smallest one is the sample with the least
// transport delay, so the running minimum tracks (true offset + minimum latency). It may rise
// by at most drift_ppm of the elapsed local time between samples (clock drift is followed
// upwards through that allowance, downwards by the minimum itself). A jump of more than
// jump_ns either way (FCU reboot, a different time base) restarts it. The mapped time is
// never later than the reception time. Constant-size state, no allocation.
#pragma once
#include <cstdint>

namespace kestrel::hal::mavlink {

class FcuClockSync {
 public:
  static constexpr std::int64_t kJumpNs = 1'000'000'000;  // 1 s
  static constexpr std::int64_t kDriftPpm = 200;           // allowance per second: 0.2 ms

  void reset() { have_ = false; }
  // Local time of an FCU sample stamped t_fcu_ns (FCU clock) and read at t_rx_ns (local).
  std::int64_t to_local(std::int64_t t_fcu_ns, std::int64_t t_rx_ns) {
    const std::int64_t d = t_rx_ns - t_fcu_ns;
    if (!have_ || t_fcu_ns + kJumpNs < last_fcu_ns_ || d > offset_ns_ + kJumpNs || d < offset_ns_ - kJumpNs) {
      have_ = true;
      offset_ns_ = d;
      ++restarts_;
    } else {
      const std::int64_t el = t_rx_ns > last_rx_ns_ ? t_rx_ns - last_rx_ns_ : 0;
      offset_ns_ += el / 1'000'000 * kDriftPpm;  // ppm of the elapsed ms, in ns
      if (d < offset_ns_) offset_ns_ = d;
    }
    last_fcu_ns_ = t_fcu_ns;
    last_rx_ns_ = t_rx_ns;
    const std::int64_t t = t_fcu_ns + offset_ns_;
    return t < t_rx_ns ? t : t_rx_ns;
  }
  bool synced() const { return have_; }
  std::int64_t offset_ns() const { return offset_ns_; }
  std::uint32_t restarts() const { return restarts_; }

 private:
  bool have_ = false;
  std::int64_t offset_ns_ = 0;
  std::int64_t last_fcu_ns_ = 0;
  std::int64_t last_rx_ns_ = 0;
  std::uint32_t restarts_ = 0;
};

}  // namespace kestrel::hal::mavlink
