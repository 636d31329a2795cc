// kestrel-bench: one executable, one subcommand per benchmark (frontend, tracker, executive,
// ...). Each bench_<name>.cpp in this folder registers itself with KESTREL_BENCH(name, fn);
// `kestrel-bench` with no argument lists them. Conventions for every benchmark:
//   --json          one JSON object per line per stage, then one with totals and ratios
//   --seed N        deterministic inputs
// Figures are medians and p99 of wall time over repetitions, plus ratios against a reference
// measured in the same run; instruction counts come from running the same subcommand under
// `valgrind --tool=callgrind` (see README "Reading the reports").
#pragma once

namespace kestrel::bench {

using BenchFn = int (*)(int argc, char** argv);

struct Registrar {
  Registrar(const char* name, const char* help, BenchFn fn);
};

}  // namespace kestrel::bench

#define KESTREL_BENCH(name, help, fn) \
  static ::kestrel::bench::Registrar kestrel_bench_registrar_##name(#name, help, fn)
