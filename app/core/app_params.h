// The parameters a ground station may tune in flight (MAVLink parameter protocol, served by
// hal/mavlink/param_protocol.h at Kestrel's camera component): the follow controller's gains
// and limits, range-checked like their YAML keys (control.*). A PARAM_SET only records the
// value; the control task applies it at the start of its cycle (take_changed() + apply(), then
// FollowController::retune: the filters and the state machine are kept), and the recorder task
// hands it to the ParamFileWriter's thread, which persists it (write DIR/FILE.tmp, fsync, rename
// over FILE, so a power loss leaves the old or the new file, never half of one). load() at init reads that file back
// ("NAME value" lines), after the YAML: what was tuned survives a restart.
#pragma once
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>

#include "algo/control/follow_params.h"
#include "hal/mavlink/param_protocol.h"

namespace kestrel::app {

class TunableParams final : public hal::mavlink::ParamStore {
 public:
  static constexpr std::size_t kCount = 6;

  explicit TunableParams(const algo::FollowParams& p) { read_from(p); }
  void read_from(const algo::FollowParams& p);
  void apply(algo::FollowParams& p) const;

  std::size_t count() const override { return kCount; }
  const char* name(std::size_t i) const override;
  float value(std::size_t i) const override { return i < kCount ? v_[i] : 0.0f; }
  int find(const char* name) const override;
  hal::mavlink::ParamSetStatus set(std::size_t i, float v) override;

  // A PARAM_SET since the last call (control task).
  bool take_changed() {
    const bool c = changed_;
    changed_ = false;
    return c;
  }
  // Persistence: "NAME value" lines. load(): false + a message naming the line on an unknown
  // name or an out-of-range value (nothing applied then); a missing file is not an error.
  bool load(const std::string& path, std::string& err);
  // A value changed since the last hand-over to the ParamFileWriter (loop side, no I/O).
  bool dirty() const { return dirty_; }
  void clear_dirty() { dirty_ = false; }
  const std::array<float, kCount>& values() const { return v_; }
  // Writes values as the file at path (path.tmp, fsync, rename). Blocking I/O: the
  // ParamFileWriter's thread, never the loop. false on an I/O error.
  static bool write_file(const std::string& path, const std::array<float, kCount>& values);

 private:
  std::array<float, kCount> v_{};
  bool changed_ = false, dirty_ = false;
};

// Persists tuned parameters off the real-time path: the recorder task offers the values
// (offer() never blocks: while the writer copies, it returns false and the task offers them
// again at its next run); a thread of normal scheduling writes the newest values offered
// (TunableParams::write_file), retrying after an I/O error. stop() (and the destructor) writes
// what is pending, then joins.
class ParamFileWriter {
 public:
  using Values = std::array<float, TunableParams::kCount>;
  ParamFileWriter() = default;
  ~ParamFileWriter() { stop(); }
  ParamFileWriter(const ParamFileWriter&) = delete;
  ParamFileWriter& operator=(const ParamFileWriter&) = delete;

  // Init time. hook (optional): called on the writer thread before every write (tests: a slow
  // hook stands for a slow disk).
  void start(const std::string& path, void (*hook)(void*) = nullptr, void* hook_ctx = nullptr);
  bool running() const { return th_.joinable(); }
  bool offer(const Values& v);  // loop side: true = handed over
  void stop();
  std::uint32_t saves() const { return saves_.load(std::memory_order_relaxed); }
  std::uint32_t errors() const { return errors_.load(std::memory_order_relaxed); }

 private:
  void run();
  std::string path_;
  void (*hook_)(void*) = nullptr;
  void* hook_ctx_ = nullptr;
  std::thread th_;
  std::mutex m_;
  std::condition_variable cv_;
  Values pending_{};
  bool have_ = false, stop_ = false;
  std::atomic<std::uint32_t> saves_{0}, errors_{0};
};

}  // namespace kestrel::app
