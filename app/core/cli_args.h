// Command-line number parsing shared by the binaries: the whole argument must be the number,
// so "abc", "5s", "nan", "inf" and out-of-range values are refused instead of silently
// becoming 0 (run forever) or a truncation.
#pragma once
#include <cmath>
#include <cstdlib>

namespace kestrel::app {

// A finite duration in seconds, > 0 and <= max_s.
inline bool parse_seconds(const char* s, double& out, double max_s = 1.0e7) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(v) || !(v > 0) || v > max_s) return false;
  out = v;
  return true;
}

}  // namespace kestrel::app
