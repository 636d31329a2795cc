// libFuzzer target: the flight-log reader over arbitrary bytes (a damaged, truncated or forged
// .klog). Invariants: open() either refuses the file or reads it; next() always ends (kEnd or
// a stop status) within one step per byte; every kOk record lies inside the file, its length
// fits the format's limit; the statistics add up.
#include <cstddef>
#include <cstdint>

#include "hal/flightlog/log_format.h"
#include "hal/flightlog/log_reader.h"

using namespace kestrel::hal::flightlog;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  LogReader r;
  if (r.open_memory(data, size) != ReadStatus::kOk) return 0;
  RecordView v;
  std::uint64_t ok = 0, steps = 0;
  for (;;) {
    const ReadStatus s = r.next(v);
    if (++steps > size + 2) __builtin_trap();  // every step consumes bytes
    if (s == ReadStatus::kOk) {
      ++ok;
      if (v.len > kMaxPayloadBytes) __builtin_trap();
      if (v.offset + kRecordHeaderBytes + v.len > size) __builtin_trap();
      if (v.len > 0 && v.payload == nullptr) __builtin_trap();
      volatile std::uint8_t sink = 0;
      for (std::uint32_t k = 0; k < v.len; ++k) sink = sink ^ v.payload[k];  // readable
      continue;
    }
    if (s == ReadStatus::kCorrupt) continue;
    if (s == ReadStatus::kEnd || s == ReadStatus::kTornTail) break;
    __builtin_trap();  // nothing else after a successful open
  }
  if (r.stats().ok != ok) __builtin_trap();
  return 0;
}
