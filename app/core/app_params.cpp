#include "app/core/app_params.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace kestrel::app {
namespace {

struct Def {
  const char* name;  // <= 16 characters (PARAM_VALUE param_id)
  const char* key;   // its row in algo::kFollowParamTable (YAML control.<key>): the range
};
constexpr std::array<Def, TunableParams::kCount> kDefs{{
    {"KST_K1", "k1"},
    {"KST_K2", "k2"},
    {"KST_K_YAW", "k_yaw"},
    {"KST_ACCEL_MAX", "accel_max_mps2"},
    {"KST_VEL_MAX", "vel_max_mps"},
    {"KST_HEIGHT_SP", "height_sp_m"},
}};

// The YAML key's range, so that a PARAM_SET and the file accept the same values.
bool in_range(std::size_t i, double v) {
  const rt::ParamDef* d = rt::find_param(algo::kFollowParamTable, kDefs[i].key);
  return d != nullptr && v >= d->min && v <= d->max;  // NaN: false
}

}  // namespace

void TunableParams::read_from(const algo::FollowParams& p) {
  v_ = {p.position.k1, p.position.k2, p.heading.k_yaw, p.position.accel_max_mps2, p.position.vel_max_mps,
        p.height.height_sp_m};
}

void TunableParams::apply(algo::FollowParams& p) const {
  p.position.k1 = v_[0];
  p.position.k2 = v_[1];
  p.heading.k_yaw = v_[2];
  p.position.accel_max_mps2 = v_[3];
  p.position.vel_max_mps = v_[4];
  p.height.height_sp_m = v_[5];
}

const char* TunableParams::name(std::size_t i) const { return i < kCount ? kDefs[i].name : ""; }

int TunableParams::find(const char* name) const {
  for (std::size_t i = 0; i < kCount; ++i)
    if (std::strncmp(name, kDefs[i].name, 16) == 0) return static_cast<int>(i);
  return -1;
}

hal::mavlink::ParamSetStatus TunableParams::set(std::size_t i, float v) {
  if (i >= kCount) return hal::mavlink::ParamSetStatus::kUnknown;
  if (!in_range(i, v)) return hal::mavlink::ParamSetStatus::kOutOfRange;
  if (v != v_[i]) {
    v_[i] = v;
    changed_ = dirty_ = true;
  }
  return hal::mavlink::ParamSetStatus::kOk;
}

bool TunableParams::load(const std::string& path, std::string& err) {
  std::ifstream in(path);
  if (!in) return true;  // nothing tuned yet
  std::array<float, kCount> v = v_;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    std::istringstream ls(line);
    std::string name;
    double x = 0;
    if (!(ls >> name) || name[0] == '#') continue;
    const int i = find(name.c_str());
    if (i < 0 || !(ls >> x) || !in_range(static_cast<std::size_t>(i), x)) {
      err = path + ":" + std::to_string(no) + ": '" + line + "' is not a known parameter with a value in range";
      return false;
    }
    v[static_cast<std::size_t>(i)] = static_cast<float>(x);
  }
  v_ = v;
  return true;
}

bool TunableParams::write_file(const std::string& path, const std::array<float, kCount>& values) {
  if (path.empty()) return false;
  const std::string tmp = path + ".tmp";
  char text[kCount * 48];
  std::size_t n = 0;
  for (std::size_t i = 0; i < kCount; ++i)
    n += static_cast<std::size_t>(std::snprintf(text + n, sizeof text - n, "%s %.9g\n", kDefs[i].name,
                                                static_cast<double>(values[i])));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, text + done, n - done);
    if (w < 0) {
      ::close(fd);
      return false;
    }
    done += static_cast<std::size_t>(w);
  }
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok && ::rename(tmp.c_str(), path.c_str()) == 0;
}

// ------------------------------------------------------------------ ParamFileWriter -----

void ParamFileWriter::start(const std::string& path, void (*hook)(void*), void* hook_ctx) {
  stop();
  path_ = path;
  hook_ = hook;
  hook_ctx_ = hook_ctx;
  stop_ = false;
  have_ = false;
  th_ = std::thread([this] { run(); });
}

bool ParamFileWriter::offer(const Values& v) {
  if (!th_.joinable()) return false;
  std::unique_lock<std::mutex> lk(m_, std::try_to_lock);  // held only while the writer copies
  if (!lk.owns_lock()) return false;
  pending_ = v;
  have_ = true;
  lk.unlock();
  cv_.notify_one();
  return true;
}

void ParamFileWriter::stop() {
  if (!th_.joinable()) return;
  {
    std::lock_guard<std::mutex> lk(m_);
    stop_ = true;
  }
  cv_.notify_one();
  th_.join();
}

void ParamFileWriter::run() {
  // Never the loop's real-time class (a thread inherits its creator's policy and priority).
  sched_param sp{};
  sp.sched_priority = 0;
  (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  std::unique_lock<std::mutex> lk(m_);
  for (;;) {
    cv_.wait(lk, [this] { return have_ || stop_; });
    if (!have_) return;  // stopping with nothing pending
    const Values v = pending_;
    have_ = false;
    const bool stopping = stop_;
    lk.unlock();
    if (hook_ != nullptr) hook_(hook_ctx_);
    const bool ok = TunableParams::write_file(path_, v);
    (ok ? saves_ : errors_).fetch_add(1, std::memory_order_relaxed);
    lk.lock();
    if (!ok && !have_) {
      pending_ = v;  // again later, unless newer values came meanwhile
      have_ = true;
      if (stopping || stop_) return;  // shutdown: one attempt
      cv_.wait_for(lk, std::chrono::seconds(1), [this] { return stop_; });
    }
  }
}

}  // namespace kestrel::app
