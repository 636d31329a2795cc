#include <catch2/catch.hpp>

#include <cstring>

#include "rtos_shim/realtime/realtime.h"

using namespace kestrel::rt;

TEST_CASE("real-time setup rejects impossible requests with a reason") {
  char err[256] = {};
  REQUIRE(set_fifo_priority(1000, err, sizeof err) == Status::kOutOfRange);
  REQUIRE(std::strstr(err, "SCHED_FIFO priority 1000") != nullptr);
  REQUIRE(set_cpu_affinity(4096, err, sizeof err) == Status::kOutOfRange);
  REQUIRE(std::strstr(err, "CPU 4096") != nullptr);
  // Pinning to CPU 0 is always allowed.
  REQUIRE(set_cpu_affinity(0, err, sizeof err) == Status::kOk);
}
