// Benewake TFmini-S / TFmini Plus serial frame parser (pure, byte at a time). Standard 9-byte
// output frame: 0x59 0x59, distance (uint16 LE, cm by default), strength (uint16 LE),
// temperature (uint16 LE, degC = raw / 8 - 256), checksum = low byte of the sum of bytes 0..7.
// A reading is valid when strength is in [100, 65535) and distance is in (0, 0xFFFF) and not
// above max_range_cm (TFmini-S reports -1 i.e. 0xFFFF, TFmini Plus 0 / strength < 100 when it
// has no return). On a bad checksum the parser resyncs by re-scanning the buffered bytes.
// No heap, no I/O.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

namespace kestrel::hal::linux_hal {

struct TfminiReading {
  std::uint16_t distance_cm = 0;
  std::uint16_t strength = 0;
  float temperature_c = 0;
  bool valid = false;  // distance trustworthy
};

struct TfminiStats {
  std::uint32_t frames = 0;
  std::uint32_t bad_checksum = 0;
  std::uint32_t invalid_readings = 0;  // frames whose reading is flagged invalid
};

class TfminiParser {
 public:
  static constexpr std::size_t kFrameLen = 9;
  static constexpr std::uint8_t kHeader = 0x59;
  static constexpr std::uint16_t kMinStrength = 100;

  explicit TfminiParser(std::uint16_t max_range_cm = 1200) : max_range_cm_(max_range_cm) {}
  // True when a frame completed; the reading is in reading().
  bool push(std::uint8_t b);
  const TfminiReading& reading() const { return reading_; }
  const TfminiStats& stats() const { return stats_; }

  // Decodes one 9-byte frame; false if header or checksum is wrong.
  static bool decode(const std::uint8_t* f, std::uint16_t max_range_cm, TfminiReading& out);

 private:
  void drop_front();
  std::array<std::uint8_t, kFrameLen> buf_{};
  std::size_t n_ = 0;
  std::uint16_t max_range_cm_;
  TfminiReading reading_{};
  TfminiStats stats_{};
};

}  // namespace kestrel::hal::linux_hal
