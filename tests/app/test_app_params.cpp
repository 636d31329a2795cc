// The MAVLink parameter protocol end to end on the Application: PARAM_REQUEST_LIST returns
// every tunable once with its index and the count, PARAM_SET echoes PARAM_VALUE and retunes
// the running controller at the next control cycle, a refused value is echoed unchanged, and
// what was set is in gcs.params_file and back after a restart.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "hal/mavlink/messages_gcs.h"
#include "hal/mavlink/parser.h"
#include "tests/app/app_rig.h"

using namespace kestrel;
namespace mav = kestrel::hal::mavlink;

namespace {
template <typename M>
void gcs_send(test::MemoryLink& link, const M& m) {
  static mav::LinkEncoder enc(255, 190);
  std::uint8_t b[mav::kMaxFrameLen];
  const std::size_t n = enc.encode(m, b, sizeof b);
  link.to_kestrel.insert(link.to_kestrel.end(), b, b + n);
}
std::vector<mav::ParamValue> param_values(const test::MemoryLink& link) {
  std::vector<mav::ParamValue> out;
  mav::Parser p;
  p.parse(link.from_kestrel.data(), link.from_kestrel.size(), [&](const mav::Frame& f) {
    if (f.msgid == mav::ParamValue::kId && f.compid == 100) out.push_back(f.as<mav::ParamValue>());
  });
  return out;
}
mav::ParamSet param_set(const char* id, float v) {
  mav::ParamSet s;
  s.target_system = 1;
  s.target_component = 100;
  std::snprintf(s.param_id, sizeof s.param_id, "%s", id);
  s.param_value = v;
  return s;
}
}  // namespace

TEST_CASE("parameters: list, set (echo, retune), refusal, persisted across a restart", "[app][param]") {
  const std::string path = "/tmp/kestrel_params_" + std::to_string(::getpid()) + ".txt";
  std::remove(path.c_str());
  test::AppRigOptions o;
  o.params_file = path;
  {
    test::AppRig r(o);
    REQUIRE(r.ok);
    r.run_s(1.0);
    mav::ParamRequestList l;
    l.target_system = 1;
    gcs_send(r.link, l);
    r.run_s(0.5);
    const auto list = param_values(r.link);
    REQUIRE(list.size() == 6);
    std::set<int> idx;
    for (const auto& v : list) {
      REQUIRE(v.param_count == 6);
      REQUIRE(v.param_type == mav::kMavParamTypeReal32);
      idx.insert(v.param_index);
    }
    REQUIRE(idx == std::set<int>{0, 1, 2, 3, 4, 5});
    REQUIRE(std::string(list[5].param_id) == "KST_HEIGHT_SP");
    REQUIRE(list[5].param_value == r.app->follow_params().height.height_sp_m);
    const float vel_before = r.app->follow_params().position.vel_max_mps;

    gcs_send(r.link, param_set("KST_HEIGHT_SP", 12.5f));
    gcs_send(r.link, param_set("KST_VEL_MAX", 100.0f));  // outside 0.1 .. 30: refused
    r.run_s(0.5);
    const auto echo = param_values(r.link);
    REQUIRE(echo.size() == 8);
    REQUIRE(std::string(echo[6].param_id) == "KST_HEIGHT_SP");
    REQUIRE(echo[6].param_value == 12.5f);
    REQUIRE(std::string(echo[7].param_id) == "KST_VEL_MAX");
    REQUIRE(echo[7].param_value == vel_before);
    // The running controller has it (applied between two control steps), the other is unchanged.
    REQUIRE(r.app->follow_params().height.height_sp_m == 12.5f);
    REQUIRE(r.app->follow_params().position.vel_max_mps == vel_before);
  }
  {  // written by the parameter writer's thread (at the latest when the Application stops)
    std::ifstream f(path);
    REQUIRE(f.good());
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    REQUIRE(text.find("KST_HEIGHT_SP 12.5") != std::string::npos);
  }
  {
    test::AppRig r(o);  // a restart: the tuned value comes back over the YAML's
    REQUIRE(r.ok);
    REQUIRE(r.app->follow_params().height.height_sp_m == 12.5f);
  }
  std::remove(path.c_str());
}

TEST_CASE("parameters: a corrupt params_file is refused at init with the line named", "[app][param]") {
  const std::string path = "/tmp/kestrel_params_bad_" + std::to_string(::getpid()) + ".txt";
  std::ofstream(path) << "KST_K1 2\nKST_NOPE 3\n";
  test::AppRigOptions o;
  o.params_file = path;
  test::AppRig r(o);
  REQUIRE_FALSE(r.ok);
  REQUIRE(r.err.find(":2:") != std::string::npos);
  std::remove(path.c_str());
}

// File I/O stays off the real-time path: while writing gcs.params_file is stuck (a slow or
// hung disk: the hook blocks the writer until released), the loop goes on; the value is on disk
// once the write can go ahead. If the loop itself wrote the file, run_s() would not return
// before the hook gave up (10 s) and `released` would be false there.
TEST_CASE("parameters: a stuck params_file write does not hold the loop", "[app][param]") {
  const std::string path = "/tmp/kestrel_params_slow_" + std::to_string(::getpid()) + ".txt";
  std::remove(path.c_str());
  std::mutex m;
  std::condition_variable cv;
  bool released = false, released_in_time = false;
  test::AppRigOptions o;
  o.params_file = path;
  o.params_write = [&] {
    std::unique_lock<std::mutex> lk(m);
    released_in_time = cv.wait_for(lk, std::chrono::seconds(10), [&] { return released; });
  };
  std::uint64_t frames_during = 0;
  {
    test::AppRig r(o);
    REQUIRE(r.ok);
    r.run_s(1.0);
    gcs_send(r.link, param_set("KST_HEIGHT_SP", 12.5f));
    const std::uint64_t before = r.app->counters().frames;
    r.run_s(1.0);  // recorder task runs: the value is handed over, the writer is stuck in the hook
    frames_during = r.app->counters().frames - before;
    REQUIRE(r.app->follow_params().height.height_sp_m == 12.5f);
    {
      std::lock_guard<std::mutex> lk(m);
      released = true;
    }
    cv.notify_all();
  }
  REQUIRE(released_in_time);
  REQUIRE(frames_during >= 25);
  std::ifstream f(path);
  REQUIRE(f.good());
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  REQUIRE(text.find("KST_HEIGHT_SP 12.5") != std::string::npos);
  std::remove(path.c_str());
}
