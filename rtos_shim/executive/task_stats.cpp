#include "rtos_shim/executive/task_stats.h"

#include <cmath>

namespace kestrel::rt {

int TaskStats::bucket_of(std::int64_t d) {
  if (d <= 1000) return 0;
  const double octaves = std::log2(static_cast<double>(d) / 1000.0);
  const int b = static_cast<int>(std::ceil(octaves * kBucketsPerOctave));
  return b >= kBuckets ? kBuckets - 1 : b;
}

std::int64_t TaskStats::bucket_upper_ns(int b) {
  return static_cast<std::int64_t>(1000.0 * std::exp2(static_cast<double>(b) / kBucketsPerOctave));
}

void TaskStats::record(std::int64_t d) {
  if (d < 0) d = 0;
  ++count_;
  if (d < min_ns_) min_ns_ = d;
  if (d > max_ns_) max_ns_ = d;
  sum_ns_ += static_cast<long double>(d);
  ++hist_[static_cast<std::size_t>(bucket_of(d))];
}

std::int64_t TaskStats::percentile_ns(double q) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += hist_[static_cast<std::size_t>(b)];
    if (seen >= rank && seen > 0) {
      const std::int64_t edge = bucket_upper_ns(b);
      return edge < max_ns_ ? edge : max_ns_;
    }
  }
  return max_ns_;
}

}  // namespace kestrel::rt
