#include <cstdio>
#include <cstring>

#include "app/bench/bench.h"

namespace kestrel::bench {
namespace {
struct Entry {
  const char* name;
  const char* help;
  BenchFn fn;
};
Entry g_entries[32];
int g_count = 0;
}  // namespace

Registrar::Registrar(const char* name, const char* help, BenchFn fn) {
  if (g_count < 32) g_entries[g_count++] = Entry{name, help, fn};
}
}  // namespace kestrel::bench

int main(int argc, char** argv) {
  using namespace kestrel::bench;
  if (argc >= 2) {
    for (int i = 0; i < g_count; ++i) {
      if (std::strcmp(argv[1], g_entries[i].name) == 0) return g_entries[i].fn(argc - 1, argv + 1);
    }
    if (std::strcmp(argv[1], "--help") != 0) std::fprintf(stderr, "kestrel-bench: unknown benchmark '%s'\n", argv[1]);
  }
  std::printf("usage: kestrel-bench <benchmark> [options]\nbenchmarks:\n");
  for (int i = 0; i < g_count; ++i) std::printf("  %-12s %s\n", g_entries[i].name, g_entries[i].help);
  return argc >= 2 && std::strcmp(argv[1], "--help") != 0 ? 2 : 0;
}
