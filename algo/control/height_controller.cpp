#include "algo/control/height_controller.h"

#include <cmath>

namespace kestrel::algo {

void HeightController::reset() {
  have_ = false;
  seen_ = false;
  h_ = hdot_ = i_ = 0.0f;
  t_acc_ = t_seen_ = 0;
  rejects_ = 0;
  last_ = HeightSampleStatus::kInvalid;
}

HeightSampleStatus HeightController::update(const HeightSample& s, float tilt_cos, std::int64_t t_ns) {
  if (seen_ && s.t_ns == t_seen_) return HeightSampleStatus::kNoNewSample;
  const bool newer = !seen_ || s.t_ns > t_seen_;
  seen_ = true;
  if (newer) t_seen_ = s.t_ns;
  float h = s.height_m;
  if (p_.tilt_compensate) h *= tilt_cos;
  if (!newer || !s.valid || !std::isfinite(h) || !std::isfinite(tilt_cos) || h < p_.range_min_m ||
      h > p_.range_max_m || s.t_ns > t_ns + 50'000'000) {
    last_ = HeightSampleStatus::kInvalid;
    return last_;
  }
  if (!have_) {
    have_ = true;
    h_ = h;
    hdot_ = 0.0f;
    t_acc_ = s.t_ns;
    rejects_ = 0;
    last_ = HeightSampleStatus::kAccepted;
    return last_;
  }
  const float dt = 1e-9f * static_cast<float>(s.t_ns - t_acc_);
  const float pred = h_ + hdot_ * dt;
  if (std::fabs(h - pred) > p_.gate_m + p_.gate_rate_mps * dt) {
    if (++rejects_ <= p_.max_rejects) {
      last_ = HeightSampleStatus::kOutlier;
      return last_;
    }
    // Persistent: a real step (terrain). Restart the filter at the new height.
    h_ = h;
    hdot_ = 0.0f;
    t_acc_ = s.t_ns;
    rejects_ = 0;
    last_ = HeightSampleStatus::kAccepted;
    return last_;
  }
  rejects_ = 0;
  if (dt > 1e-4f && dt < 1.0f) {
    const float rate = (h - h_) / dt;
    const float a = dt / (p_.deriv_tau_s + dt);
    hdot_ += a * (rate - hdot_);
  } else {
    hdot_ = 0.0f;
  }
  h_ = h;
  t_acc_ = s.t_ns;
  last_ = HeightSampleStatus::kAccepted;
  return last_;
}

float HeightController::command(OutputMode mode, float dt_s, bool hold) {
  if (hold || !have_) return 0.0f;
  const PidGains& g = (mode == OutputMode::kAccel) ? p_.accel : p_.vel;
  const float e = p_.height_sp_m - h_;
  const float pd = g.kp * e - g.kd * hdot_;  // derivative on measurement
  const float u_unsat = pd + i_;
  const bool sat_hi = u_unsat > g.out_max, sat_lo = u_unsat < -g.out_max;
  // Conditional integration: not while saturated in the direction the error pushes.
  if (!((sat_hi && e > 0) || (sat_lo && e < 0))) {
    i_ += g.ki * e * dt_s;
    i_ = std::fmax(-g.i_max, std::fmin(g.i_max, i_));
  }
  const float u = pd + i_;
  return std::fmax(-g.out_max, std::fmin(g.out_max, u));
}

}  // namespace kestrel::algo
