// Status codes shared by the fixed-capacity containers and the rtos_shim services.
// Kestrel reports failure by value: no exceptions anywhere below app/.
#pragma once
#include <cstdint>

namespace kestrel::rt {

enum class Status : std::uint8_t {
  kOk = 0,
  kFull,             // capacity reached; nothing was written
  kEmpty,            // nothing to read
  kOutOfRange,       // index or value outside the valid range
  kInvalidArgument,  // argument rejected (NaN, null, wrong size)
  kNotPermitted,     // the OS refused (e.g. SCHED_FIFO without CAP_SYS_NICE)
  kUnavailable,      // resource absent or not ready
  kTimeout,
  kIoError,
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kFull: return "full";
    case Status::kEmpty: return "empty";
    case Status::kOutOfRange: return "out of range";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kNotPermitted: return "not permitted";
    case Status::kUnavailable: return "unavailable";
    case Status::kTimeout: return "timeout";
    case Status::kIoError: return "i/o error";
  }
  return "?";
}

constexpr bool ok(Status s) { return s == Status::kOk; }

}  // namespace kestrel::rt
