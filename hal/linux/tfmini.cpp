#include "hal/linux/tfmini.h"

namespace kestrel::hal::linux_hal {

Tfmini::Tfmini(FcuLink& link, const rt::Clock& clock, float min_range_m, float max_range_m)
    : link_(link),
      clock_(clock),
      parser_(static_cast<std::uint16_t>(max_range_m > 0 && max_range_m < 600 ? max_range_m * 100.0f : 1200)) {
  sample_.min_m = min_range_m;
  sample_.max_m = max_range_m;
}

void Tfmini::poll() {
  std::uint8_t buf[128];
  for (int k = 0; k < 8; ++k) {  // at most 1 KiB per call
    std::size_t n = 0;
    const LinkStatus s = link_.read(buf, sizeof buf, n);
    link_error_ = s == LinkStatus::kError || s == LinkStatus::kClosed;
    if (s != LinkStatus::kOk || n == 0) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (parser_.push(buf[i])) {
        const TfminiReading& r = parser_.reading();
        sample_.distance_m = 0.01f * static_cast<float>(r.distance_cm);
        sample_.valid = r.valid && sample_.distance_m >= sample_.min_m;
        sample_.quality = static_cast<std::uint8_t>(r.strength >= 1000 ? 100 : r.strength / 10);
        sample_.t_ns = clock_.now_ns();
        ++sample_.seq;
        have_ = true;
      }
    }
  }
}

SensorStatus Tfmini::latest(RangeSample& out) const {
  if (link_error_) return SensorStatus::kError;
  if (!have_) return SensorStatus::kNoData;
  out = sample_;
  return SensorStatus::kOk;
}

}  // namespace kestrel::hal::linux_hal
