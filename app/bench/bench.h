// kestrel-bench: one executable, one subcommand per benchmark (frontend, tracker, executive,
// ...). Each bench_<name>.cpp in this folder registers itself with KESTREL_BENCH(name, fn);
// `kestrel-bench` with no argument lists them. Conventions for every benchmark:
//   --json          one JSON object per line per stage, then one with totals and ratios
//   --seed N        deterministic inputs
// Figures are medians and p99 of wall time over repetitions, plus ratios against a reference
// measured in the same run; instruction counts come from running the same subcommand under
// `valgrind --tool=callgrind` (see README "Reading the reports").
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace kestrel::bench {

// A sample of timings (host side; benchmarks may allocate) with nearest-rank quantiles.
struct Series {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double q(double p) const {
    if (v.empty()) return 0;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    const std::size_t i =
        std::min(s.size() - 1, static_cast<std::size_t>(p * static_cast<double>(s.size() - 1) + 0.5));
    return s[i];
  }
};

// The options every micro-benchmark takes: --json, --reps N, --seed N (others are ignored here).
struct CommonArgs {
  bool json = false;
  int reps = 50;
  std::uint32_t seed = 1;
};
inline CommonArgs parse_common(int argc, char** argv, int default_reps = 50) {
  CommonArgs a;
  a.reps = default_reps;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) a.json = true;
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) a.reps = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) a.seed = static_cast<std::uint32_t>(std::atoi(argv[++i]));
  }
  return a;
}

using BenchFn = int (*)(int argc, char** argv);

struct Registrar {
  Registrar(const char* name, const char* help, BenchFn fn);
};

}  // namespace kestrel::bench

#define KESTREL_BENCH(name, help, fn) \
  static ::kestrel::bench::Registrar kestrel_bench_registrar_##name(#name, help, fn)
