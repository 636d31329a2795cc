// TFmini-S / TFmini Plus rangefinder driver: drains a byte link (a SerialPort at 115200 baud,
// the sensor's default) through TfminiParser and serves the newest reading as hal::Rangefinder,
// stamped with the Clock at reception. Mounting: downward. Range limits 0.1 .. 12 m (TFmini-S;
// set max_range_m for the Plus). No heap.
#pragma once
#include <cstdint>

#include "hal/interfaces/fcu_link.h"
#include "hal/interfaces/rangefinder.h"
#include "hal/linux/tfmini_parser.h"
#include "rtos_shim/clock/clock.h"

namespace kestrel::hal::linux_hal {

class Tfmini final : public Rangefinder {
 public:
  Tfmini(FcuLink& link, const rt::Clock& clock, float min_range_m = 0.1f, float max_range_m = 12.0f);
  // Reads whatever bytes are there (bounded) and updates the latest sample.
  void poll();
  SensorStatus latest(RangeSample& out) const override;
  const TfminiParser& parser() const { return parser_; }

 private:
  FcuLink& link_;
  const rt::Clock& clock_;
  TfminiParser parser_;
  RangeSample sample_{};
  bool have_ = false;
  bool link_error_ = false;
};

}  // namespace kestrel::hal::linux_hal
