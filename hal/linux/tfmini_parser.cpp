#include "hal/linux/tfmini_parser.h"

namespace kestrel::hal::linux_hal {

bool TfminiParser::decode(const std::uint8_t* f, std::uint16_t max_range_cm, TfminiReading& out) {
  if (f[0] != kHeader || f[1] != kHeader) return false;
  unsigned sum = 0;
  for (std::size_t i = 0; i < 8; ++i) sum += f[i];
  if (static_cast<std::uint8_t>(sum & 0xFF) != f[8]) return false;
  out.distance_cm = static_cast<std::uint16_t>(f[2] | (f[3] << 8));
  out.strength = static_cast<std::uint16_t>(f[4] | (f[5] << 8));
  const unsigned temp_raw = static_cast<unsigned>(f[6] | (f[7] << 8));
  out.temperature_c = static_cast<float>(temp_raw) / 8.0f - 256.0f;
  out.valid = out.strength >= kMinStrength && out.strength != 0xFFFF && out.distance_cm != 0 &&
              out.distance_cm != 0xFFFF && out.distance_cm <= max_range_cm;
  return true;
}

void TfminiParser::drop_front() {
  // Drop byte 0 and keep from the next header byte on (re-scan what is buffered).
  std::size_t j = 1;
  while (j < n_ && buf_[j] != kHeader) ++j;
  for (std::size_t i = j; i < n_; ++i) buf_[i - j] = buf_[i];
  n_ -= j;
}

bool TfminiParser::push(std::uint8_t b) {
  buf_[n_++] = b;
  for (;;) {
    if (n_ >= 1 && buf_[0] != kHeader) {
      drop_front();
      continue;
    }
    if (n_ >= 2 && buf_[1] != kHeader) {
      drop_front();
      continue;
    }
    if (n_ < kFrameLen) return false;
    TfminiReading r;
    if (decode(buf_.data(), max_range_cm_, r)) {
      reading_ = r;
      ++stats_.frames;
      if (!r.valid) ++stats_.invalid_readings;
      n_ = 0;
      return true;
    }
    ++stats_.bad_checksum;
    drop_front();
  }
}

}  // namespace kestrel::hal::linux_hal
