// Per-task run-time statistics of the cyclic executive: count, min/mean/max, a fixed
// geometric histogram (8 buckets per octave from 1 us, ~9 % resolution) for percentiles,
// and the overrun / slip / skip counters. Fixed size, no allocation.
#pragma once
#include <array>
#include <cstdint>

namespace kestrel::rt {

class TaskStats {
 public:
  static constexpr int kBucketsPerOctave = 8;
  static constexpr int kOctaves = 24;  // 1 us .. ~16 s
  static constexpr int kBuckets = kBucketsPerOctave * kOctaves + 1;

  void record(std::int64_t duration_ns);
  void reset() { *this = TaskStats{}; }

  std::uint64_t count() const { return count_; }
  std::int64_t min_ns() const { return count_ ? min_ns_ : 0; }
  std::int64_t max_ns() const { return max_ns_; }
  std::int64_t mean_ns() const { return count_ ? static_cast<std::int64_t>(sum_ns_ / count_) : 0; }
  // Upper edge of the histogram bucket holding quantile q (0..1), clamped to max_ns().
  std::int64_t percentile_ns(double q) const;

  // Bucket index of a duration, and the upper edge of a bucket (exposed for tests).
  static int bucket_of(std::int64_t duration_ns);
  static std::int64_t bucket_upper_ns(int bucket);

  std::uint64_t overruns = 0;  // ran longer than its budget
  std::uint64_t slips = 0;     // started later than release + tolerance
  std::uint64_t skips = 0;     // a release was missed because its frame was skipped

 private:
  std::uint64_t count_ = 0;
  std::int64_t min_ns_ = INT64_MAX;
  std::int64_t max_ns_ = 0;
  long double sum_ns_ = 0;
  std::array<std::uint32_t, kBuckets> hist_{};
};

}  // namespace kestrel::rt
