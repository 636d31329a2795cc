// Rangefinder interface (AP_HAL style): the newest distance reading from a downward range
// sensor (TFmini on a UART, DISTANCE_SENSOR from the FCU, the simulator). `valid` is false when
// the device reports no return or a reading outside [min_m, max_m]; distance_m is then
// meaningless. No heap; latest() only copies.
#pragma once
#include <cstdint>

#include "hal/interfaces/imu.h"  // SensorStatus

namespace kestrel::hal {

struct RangeSample {
  float distance_m = 0;
  float min_m = 0;             // sensor's valid range
  float max_m = 0;
  std::int64_t t_ns = 0;       // time of validity in the receiver's clock
  std::uint32_t seq = 0;       // increments with every new sample
  std::uint8_t quality = 255;  // 0..100 signal quality, 255 = unknown
  bool valid = false;
};

class Rangefinder {
 public:
  virtual ~Rangefinder() = default;
  virtual SensorStatus latest(RangeSample& out) const = 0;
};

}  // namespace kestrel::hal
