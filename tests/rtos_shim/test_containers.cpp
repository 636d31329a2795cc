#include <catch2/catch.hpp>

#include "rtos_shim/containers/object_pool.h"
#include "rtos_shim/containers/ring_buffer.h"
#include "rtos_shim/containers/static_vector.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::rt;

namespace {
// A function written against the size-erased base works for any capacity.
int sum(const IVector<int>& v) {
  int s = 0;
  for (int x : v) s += x;
  return s;
}
}  // namespace

TEST_CASE("StaticVector refuses to grow past capacity and leaves contents intact") {
  StaticVector<int, 3> v;
  REQUIRE(v.push_back(1) == Status::kOk);
  REQUIRE(v.push_back(2) == Status::kOk);
  REQUIRE(v.emplace_back(3) == Status::kOk);
  REQUIRE(v.full());
  REQUIRE(v.push_back(4) == Status::kFull);
  REQUIRE(v.append() == nullptr);
  REQUIRE(v.resize(4) == Status::kFull);
  REQUIRE(v.insert(0, 9) == Status::kFull);
  REQUIRE(v.size() == 3);
  REQUIRE(sum(v) == 6);
  REQUIRE(v.at(3) == nullptr);
  REQUIRE(*v.at(2) == 3);
}

TEST_CASE("StaticVector erase, insert, erase_if and pop keep order and report misuse") {
  StaticVector<int, 8> v;
  for (int i = 0; i < 6; ++i) REQUIRE(v.push_back(i) == Status::kOk);
  REQUIRE(v.erase(1) == Status::kOk);  // 0 2 3 4 5
  REQUIRE(v[1] == 2);
  REQUIRE(v.erase(10) == Status::kOutOfRange);
  REQUIRE(v.erase_unordered(0) == Status::kOk);  // 5 2 3 4
  REQUIRE(v[0] == 5);
  REQUIRE(v.insert(1, 7) == Status::kOk);  // 5 7 2 3 4
  REQUIRE(v[1] == 7);
  REQUIRE(v.insert(9, 1) == Status::kOutOfRange);
  REQUIRE(v.erase_if([](int x) { return x % 2 == 1; }) == 3);  // 2 4
  REQUIRE(v.size() == 2);
  REQUIRE(v[0] == 2);
  REQUIRE(v[1] == 4);
  v.clear();
  REQUIRE(v.pop_back() == Status::kEmpty);
}

TEST_CASE("StaticVector copies between capacities through the base, refusing a misfit") {
  StaticVector<int, 4> big;
  for (int i = 0; i < 4; ++i) (void)big.push_back(i);
  StaticVector<int, 2> small;
  REQUIRE(small.assign(big) == Status::kFull);
  REQUIRE(small.empty());
  StaticVector<int, 4> copy = big;
  REQUIRE(copy.size() == 4);
  REQUIRE(copy.data() != big.data());
  copy[0] = 42;
  REQUIRE(big[0] == 0);
}

TEST_CASE("RingBuffer is FIFO, refuses when full, overwrites oldest on request") {
  RingBuffer<int, 3> r;
  int out = 0;
  REQUIRE(r.pop_into(out) == Status::kEmpty);
  REQUIRE(r.push(1) == Status::kOk);
  REQUIRE(r.push(2) == Status::kOk);
  REQUIRE(r.push(3) == Status::kOk);
  REQUIRE(r.push(4) == Status::kFull);
  REQUIRE(r.front() == 1);
  REQUIRE(r.back() == 3);
  REQUIRE(r.push_overwrite(4));
  REQUIRE(r[0] == 2);
  REQUIRE(r[2] == 4);
  REQUIRE(r.at(3) == nullptr);
  REQUIRE(r.pop_into(out) == Status::kOk);
  REQUIRE(out == 2);
  for (int i = 0; i < 100; ++i) (void)r.push_overwrite(i);  // wraps many times
  REQUIRE(r.size() == 3);
  REQUIRE(r[0] == 97);
  REQUIRE(r.back() == 99);
}

TEST_CASE("ObjectPool hands out distinct slots, returns nullptr when exhausted, catches bad release") {
  ObjectPool<double, 2> p;
  double* a = p.acquire();
  double* b = p.acquire();
  REQUIRE(a != nullptr);
  REQUIRE(b != nullptr);
  REQUIRE(a != b);
  REQUIRE(p.acquire() == nullptr);
  REQUIRE(p.release(a) == Status::kOk);
  REQUIRE(p.release(a) == Status::kInvalidArgument);  // double release
  double outside = 0;
  REQUIRE(p.release(&outside) == Status::kInvalidArgument);
  REQUIRE(p.available() == 1);
  REQUIRE(p.acquire() == a);
}

TEST_CASE("containers never touch the heap") {
  REQUIRE_NO_ALLOC({
    StaticVector<int, 64> v;
    for (int i = 0; i < 100; ++i) (void)v.push_back(i);
    RingBuffer<int, 16> r;
    for (int i = 0; i < 100; ++i) (void)r.push_overwrite(i);
    ObjectPool<int, 8> p;
    for (int i = 0; i < 10; ++i) (void)p.acquire();
  });
}
