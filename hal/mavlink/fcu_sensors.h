// HAL sensor adapters over the FCU protocol: FcuImuSource implements hal::Imu from
// ATTITUDE_QUATERNION (+ HIGHRES_IMU acceleration); FcuRangefinder implements hal::Rangefinder
// from the downward DISTANCE_SENSOR. Both only copy the protocol's latest decoded state;
// sample times are Kestrel reception times. No heap.
#pragma once
#include "hal/interfaces/imu.h"
#include "hal/interfaces/rangefinder.h"
#include "hal/mavlink/fcu_protocol.h"

namespace kestrel::hal::mavlink {

class FcuImuSource final : public Imu {
 public:
  explicit FcuImuSource(const FcuProtocol& fcu) : fcu_(fcu) {}
  SensorStatus latest(ImuSample& out) const override {
    const FcuAttitude& a = fcu_.attitude();
    const FcuImu& i = fcu_.imu();
    if (!a.valid && !i.valid) return SensorStatus::kNoData;
    for (int k = 0; k < 4; ++k) out.q_nb[k] = a.q_nb[k];
    for (int k = 0; k < 3; ++k) {
      out.rates_body_rad_s[k] = a.valid ? a.rates_body_rad_s[k] : i.gyro_rad_s[k];
      out.accel_body_m_s2[k] = i.accel_m_s2[k];
    }
    out.attitude_valid = a.valid;
    out.rates_valid = a.valid || i.valid;
    out.accel_valid = i.valid;
    out.t_ns = a.valid ? a.t_ns : i.t_ns;
    out.seq = a.seq + i.seq;
    return fcu_.link_state() == LinkState::kLost ? SensorStatus::kError : SensorStatus::kOk;
  }

 private:
  const FcuProtocol& fcu_;
};

class FcuRangefinder final : public Rangefinder {
 public:
  explicit FcuRangefinder(const FcuProtocol& fcu) : fcu_(fcu) {}
  SensorStatus latest(RangeSample& out) const override {
    const FcuDistance& d = fcu_.distance();
    if (!d.valid) return SensorStatus::kNoData;
    out.distance_m = d.distance_m;
    out.min_m = d.min_m;
    out.max_m = d.max_m;
    out.t_ns = d.t_ns;
    out.seq = d.seq;
    out.quality = d.quality;
    out.valid = d.in_range && d.orientation == kMavSensorRotationPitch270;
    return fcu_.link_state() == LinkState::kLost ? SensorStatus::kError : SensorStatus::kOk;
  }

 private:
  const FcuProtocol& fcu_;
};

}  // namespace kestrel::hal::mavlink
