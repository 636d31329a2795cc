// Height controller of the target-following loop (paper "Target-Following Controller" part 1):
// a PID on height above ground from the rangefinder. Readings outside [range_min, range_max],
// flagged invalid or non-finite are invalid; a valid reading more than gate_m + gate_rate*dt
// from the prediction h + h_dot dt is an outlier (after max_rejects consecutive outliers it is
// accepted as a terrain step and the filter restarts there). On an invalid/outlier reading the
// controller HOLDS: zero vertical command, integrator and filters frozen. The derivative acts
// on the low-passed measured height rate (no derivative kick on set-point changes); the
// integrator is clamped to +-i_max and frozen while the output saturates in the error's
// direction (anti-windup). Output convention: up_cmd is positive UP (climb); the NED z command
// is -up_cmd. Accel or velocity output use separate gain sets (HeightParams::accel / vel).
// No allocation.
#pragma once
#include <cstdint>

#include "algo/control/follow_params.h"
#include "algo/types/types.h"

namespace kestrel::algo {

enum class HeightSampleStatus : std::uint8_t {
  kAccepted = 0,
  kNoNewSample,  // same timestamp as the last one seen
  kInvalid,      // flag false, non-finite, out of range, or stamped in the future
  kOutlier,      // rejected by the gate
};

class HeightController {
 public:
  void set_params(const HeightParams& p) { p_ = p; }
  void reset();          // forget everything (filters and integrator)
  void reset_integrator() { i_ = 0.0f; }
  // Feed the latest sample (called every control step; repeated samples are ignored).
  // tilt_cos: cos(roll) cos(pitch), used only if tilt_compensate.
  HeightSampleStatus update(const HeightSample& s, float tilt_cos, std::int64_t t_ns);
  // PID command for one step (up positive). hold = true gives 0 and freezes the integrator.
  float command(OutputMode mode, float dt_s, bool hold);

  bool has_height() const { return have_; }
  float height_m() const { return h_; }
  float height_rate_mps() const { return hdot_; }
  std::int64_t last_accepted_ns() const { return t_acc_; }
  HeightSampleStatus last_status() const { return last_; }

 private:
  HeightParams p_;
  bool have_ = false;
  float h_ = 0, hdot_ = 0, i_ = 0;
  std::int64_t t_acc_ = 0;      // time of the last accepted sample
  std::int64_t t_seen_ = 0;     // time of the last sample seen
  bool seen_ = false;
  int rejects_ = 0;
  HeightSampleStatus last_ = HeightSampleStatus::kInvalid;
};

}  // namespace kestrel::algo
