// Attitude / IMU source interface (AP_HAL style): the newest attitude quaternion, body rates
// and specific force, as the FCU (hal/linux via MAVLink), the simulator or a replay reports
// them. Plain floats (no Eigen) so the HAL depends on rtos_shim only; the app maps an ImuSample
// onto algo::Attitude. Conventions: world NED, body FRD, q_nb rotates body -> NED, stored
// (w, x, y, z). No heap; latest() only copies.
#pragma once
#include <cstdint>

namespace kestrel::hal {

enum class SensorStatus : std::uint8_t {
  kOk = 0,   // `out` holds the newest sample
  kNoData,   // no sample has arrived yet; `out` unchanged
  kError,    // source failed (link lost, device error)
};

constexpr const char* to_string(SensorStatus s) {
  switch (s) {
    case SensorStatus::kOk: return "ok";
    case SensorStatus::kNoData: return "no data";
    case SensorStatus::kError: return "error";
  }
  return "?";
}

struct ImuSample {
  float q_nb[4] = {1, 0, 0, 0};          // w, x, y, z; body FRD -> world NED
  float rates_body_rad_s[3] = {0, 0, 0}; // roll, pitch, yaw rate (FRD)
  float accel_body_m_s2[3] = {0, 0, 0};  // specific force, FRD (about -9.81 on z at rest)
  std::int64_t t_ns = 0;                 // time of validity in the receiver's clock
  std::uint32_t seq = 0;                 // increments with every new sample: detects "new"
  bool attitude_valid = false;
  bool rates_valid = false;
  bool accel_valid = false;
};

class Imu {
 public:
  virtual ~Imu() = default;
  // The newest sample received so far (callers judge staleness from t_ns / seq).
  virtual SensorStatus latest(ImuSample& out) const = 0;
};

}  // namespace kestrel::hal
