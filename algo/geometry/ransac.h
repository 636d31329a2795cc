// Shared pieces of the two-view geometry estimators (homography.h, essential.h): the status
// enum, RANSAC parameters, the compile-time capacity kMaxCorrespondences, a small seeded PRNG
// (splitmix64 seeding a xoshiro256**; no global state, no heap) and the adaptive RANSAC
// iteration count N = log(1 - confidence) / log(1 - w^s) (Fischler & Bolles; the paper uses
// RANSAC inside findHomography / findEssentialMat, Section "Estimate Homography/Essential").
// All geometry works on NORMALIZED, undistorted image coordinates eps = (x/z, y/z), in double.
// Capacity: at most kMaxCorrespondences correspondences per call; more -> kTooManyPoints.
#pragma once
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace kestrel::algo {

constexpr std::size_t kMaxCorrespondences = 2048;

enum class GeometryStatus : std::uint8_t {
  kOk = 0,
  kTooFewPoints,    // fewer than the minimal sample (4 for H, 5 for E), or spans of unequal size
  kTooManyPoints,   // more than kMaxCorrespondences
  kInvalidParams,   // threshold <= 0 / non-finite, confidence outside (0,1), max_iterations < 1
  kNonFinite,       // an input coordinate is NaN or inf
  kDegenerate,      // every sample drawn was degenerate (identical / collinear points)
  kNoConsensus,     // no model reached the minimal inlier count
};

const char* to_string(GeometryStatus s);

struct RansacParams {
  // Inlier threshold in normalized image units: transfer distance |cur - pi(H prev)| for the
  // homography (the paper's eta1), Sampson distance for the essential matrix. Use
  // threshold_px * CameraModel::normalized_per_pixel().
  double threshold = 2.0e-3;
  double confidence = 0.999;      // adaptive stop: P(at least one all-inlier sample)
  int max_iterations = 1000;      // hard cap on hypotheses
  int min_iterations = 0;         // lower cap (0: purely adaptive)
  std::uint64_t seed = 0x5eed;    // PRNG seed: equal inputs + seed -> equal output
  bool local_optimization = true; // least-squares refit + Gauss-Newton on the inliers
  // Smallest consensus accepted as a model (kNoConsensus below it). 0: the default
  // min(N, max(minimal sample + 2, 5 % of N)).
  std::size_t min_inliers = 0;
};

inline std::size_t ransac_min_inliers(const RansacParams& p, std::size_t n, std::size_t minimal) {
  if (p.min_inliers > 0) return p.min_inliers;
  std::size_t m = minimal + 2;
  const std::size_t pct = (n + 19) / 20;
  if (pct > m) m = pct;
  return m < n ? m : n;
}

// xoshiro256** seeded with splitmix64. Deterministic, 32 bytes of state.
class Prng {
 public:
  explicit Prng(std::uint64_t seed) {
    for (auto& w : s_) {
      seed += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      w = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < n / 2^64).
  std::uint32_t below(std::uint32_t n) {
    // floor(x * n / 2^64) from two 32x32 -> 64 products: exact, and no __int128 (armhf has none).
    const std::uint64_t x = next();
    const std::uint64_t hi = (x >> 32) * n, lo = (x & 0xffffffffull) * n;
    return static_cast<std::uint32_t>((hi + (lo >> 32)) >> 32);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

// Hypotheses needed so that P(one all-inlier sample of size s) >= confidence, given the
// inlier ratio w; clamped to [1, cap].
inline int ransac_iterations_needed(double inlier_ratio, int sample_size, double confidence, int cap) {
  if (inlier_ratio >= 1.0) return 1;
  if (inlier_ratio <= 0.0) return cap;
  const double p_good = std::pow(inlier_ratio, sample_size);
  if (p_good <= 1e-300) return cap;
  const double denom = std::log1p(-p_good);
  if (!(denom < 0.0)) return cap;
  const double n = std::log(1.0 - confidence) / denom;
  if (!(n < static_cast<double>(cap))) return cap;
  return n < 1.0 ? 1 : static_cast<int>(std::ceil(n));
}

// Validates the common arguments; kOk if the estimator may proceed.
GeometryStatus check_ransac_inputs(std::size_t n_prev, std::size_t n_cur, std::size_t minimal,
                                   const RansacParams& p);

}  // namespace kestrel::algo
