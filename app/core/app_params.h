// The parameters a ground station may tune in flight (MAVLink parameter protocol, served by
// hal/mavlink/param_protocol.h at Kestrel's camera component): the follow controller's gains
// and limits, range-checked like their YAML keys (control.*). A PARAM_SET only records the
// value; the control task applies it at the start of its cycle (take_changed() + apply(), then
// FollowController::retune: the filters and the state machine are kept), and the recorder task
// persists it (save_if_dirty(): write DIR/FILE.tmp, fsync, rename over FILE, so a power loss
// leaves the old or the new file, never half of one). load() at init reads that file back
// ("NAME value" lines), after the YAML: what was tuned survives a restart.
#pragma once
#include <array>
#include <cstddef>
#include <string>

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
  // Writes the file when a value changed since the last save (recorder task; blocking I/O).
  // path must stay valid; false on an I/O error (retried at the next call).
  bool save_if_dirty(const char* path);
  std::uint32_t saves() const { return saves_; }

 private:
  std::array<float, kCount> v_{};
  bool changed_ = false, dirty_ = false;
  std::uint32_t saves_ = 0;
};

}  // namespace kestrel::app
