// libFuzzer target: the TFmini frame parser over arbitrary bytes. Every reading it reports must
// re-encode to a frame that decodes to the same reading.
#include <cstddef>
#include <cstdint>

#include "hal/linux/tfmini_parser.h"

using namespace kestrel::hal::linux_hal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  TfminiParser p(size > 0 ? static_cast<std::uint16_t>(100 + data[0] * 20) : 1200);
  std::uint32_t frames = 0;
  for (std::size_t i = 0; i < size; ++i) {
    if (!p.push(data[i])) continue;
    ++frames;
    const TfminiReading& r = p.reading();
    std::uint8_t f[9] = {0x59, 0x59, static_cast<std::uint8_t>(r.distance_cm),
                         static_cast<std::uint8_t>(r.distance_cm >> 8),
                         static_cast<std::uint8_t>(r.strength), static_cast<std::uint8_t>(r.strength >> 8),
                         0, 0, 0};
    const unsigned t = static_cast<unsigned>((r.temperature_c + 256.0f) * 8.0f + 0.5f);
    f[6] = static_cast<std::uint8_t>(t);
    f[7] = static_cast<std::uint8_t>(t >> 8);
    unsigned s = 0;
    for (int k = 0; k < 8; ++k) s += f[k];
    f[8] = static_cast<std::uint8_t>(s);
    TfminiReading back;
    if (!TfminiParser::decode(f, 65535, back)) __builtin_trap();
    if (back.distance_cm != r.distance_cm || back.strength != r.strength) __builtin_trap();
  }
  if (p.stats().frames != frames) __builtin_trap();
  if (frames > size / TfminiParser::kFrameLen) __builtin_trap();
  return 0;
}
