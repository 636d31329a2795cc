#include <catch2/catch.hpp>

#include <cstdlib>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "rtos_shim/heap/heap_counter.h"
#include "tests/support/alloc_guard.h"

using kestrel::test::AllocGuard;

TEST_CASE("allocation guard is live in this build") { REQUIRE(kestrel::test::alloc_guard_active()); }

TEST_CASE("allocation guard counts malloc, new and std containers while armed, not after") {
  AllocGuard g(false);
  void* volatile p = std::malloc(100);
  std::free(p);
  REQUIRE(g.count() == 1);
  auto q = std::make_unique<int>(3);
  REQUIRE(g.count() == 2);
  std::vector<int> v(10);
  REQUIRE(g.count() == 3);
  REQUIRE(g.bytes() >= 100 + sizeof(int) + 10 * sizeof(int));
  g.disarm();
  std::vector<int> w(10);
  REQUIRE(g.count() == 3);
}

TEST_CASE("allocation guard sees no allocation in fixed-size Eigen arithmetic") {
  Eigen::Matrix4f a = Eigen::Matrix4f::Identity();
  Eigen::Vector4f x(1, 2, 3, 4);
  AllocGuard g;
  for (int i = 0; i < 100; ++i) x = a * x + x;
  REQUIRE(g.count() == 0);
  REQUIRE(x(0) > 1.0f);
}

TEST_CASE("heap counter: a HeapPause scope is not counted, counting resumes after it") {
  AllocGuard g(false);
  {
    kestrel::rt::HeapPause pause;
    std::vector<int> v(10);
    REQUIRE(g.count() == 0);
  }
  std::vector<int> w(10);
  REQUIRE(g.count() == 1);
}
