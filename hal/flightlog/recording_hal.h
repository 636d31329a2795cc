// Recording HAL decorators: wrap a live Camera / Imu / Rangefinder / FcuLink and log what each
// call delivers into a FlightRecorder, stamped with the loop clock (the time the app saw it):
// a grabbed frame (and the camera info once), a grab that failed with anything but kNoFrame,
// every new IMU / rangefinder sample (by seq) the app read, FCU bytes read and bytes accepted
// for writing. The app uses the decorators in place of the devices, so the log holds exactly
// the inputs it consumed and ReplayHal (replay_hal.h) can feed them back at the same loop
// times. Same thread and no-heap rules as the wrapped device and FlightRecorder's producer side.
#pragma once
#include <cstdint>

#include "hal/flightlog/log_writer.h"
#include "hal/interfaces/hal.h"

namespace kestrel::hal::flightlog {

class RecordingCamera final : public Camera {
 public:
  RecordingCamera(Camera& inner, FlightRecorder& rec, const rt::Clock& clock) : in_(inner), rec_(rec), clock_(clock) {}
  CameraStatus grab(FrameBuffer& out, std::int64_t timeout_ns) override {
    const CameraStatus s = in_.grab(out, timeout_ns);
    const std::int64_t t = clock_.now_ns();
    if (!info_logged_) {
      info_logged_ = rec_.log_camera_info(t, in_.info()) == LogStatus::kOk;
    }
    if (s == CameraStatus::kOk) {
      (void)rec_.log_frame(t, out.view());
    } else if (s != CameraStatus::kNoFrame) {
      (void)rec_.log_camera_event(t, s);
    }
    return s;
  }
  CameraInfo info() const override { return in_.info(); }
  const char* last_error() const override { return in_.last_error(); }

 private:
  Camera& in_;
  FlightRecorder& rec_;
  const rt::Clock& clock_;
  bool info_logged_ = false;
};

class RecordingImu final : public Imu {
 public:
  RecordingImu(const Imu& inner, FlightRecorder& rec, const rt::Clock& clock) : in_(inner), rec_(rec), clock_(clock) {}
  SensorStatus latest(ImuSample& out) const override {
    const SensorStatus s = in_.latest(out);
    if (s == SensorStatus::kOk && (!any_ || out.seq != last_seq_)) {
      any_ = true;
      last_seq_ = out.seq;
      (void)rec_.log_imu(clock_.now_ns(), out);
    }
    return s;
  }

 private:
  const Imu& in_;
  FlightRecorder& rec_;
  const rt::Clock& clock_;
  mutable bool any_ = false;
  mutable std::uint32_t last_seq_ = 0;
};

class RecordingRangefinder final : public Rangefinder {
 public:
  RecordingRangefinder(const Rangefinder& inner, FlightRecorder& rec, const rt::Clock& clock)
      : in_(inner), rec_(rec), clock_(clock) {}
  SensorStatus latest(RangeSample& out) const override {
    const SensorStatus s = in_.latest(out);
    if (s == SensorStatus::kOk && (!any_ || out.seq != last_seq_)) {
      any_ = true;
      last_seq_ = out.seq;
      (void)rec_.log_range(clock_.now_ns(), out);
    }
    return s;
  }

 private:
  const Rangefinder& in_;
  FlightRecorder& rec_;
  const rt::Clock& clock_;
  mutable bool any_ = false;
  mutable std::uint32_t last_seq_ = 0;
};

// The FCU's UART (kFcuRx / kFcuTx), or with gcs = true the ground station's link (kGcsRx /
// kGcsTx).
class RecordingFcuLink final : public FcuLink {
 public:
  RecordingFcuLink(FcuLink& inner, FlightRecorder& rec, const rt::Clock& clock, bool gcs = false)
      : in_(inner), rec_(rec), clock_(clock), gcs_(gcs) {}
  LinkStatus read(std::uint8_t* buf, std::size_t cap, std::size_t& n) override {
    const LinkStatus s = in_.read(buf, cap, n);
    if (n > 0) (void)(gcs_ ? rec_.log_gcs_rx(clock_.now_ns(), buf, n) : rec_.log_fcu_rx(clock_.now_ns(), buf, n));
    return s;
  }
  LinkStatus write(const std::uint8_t* buf, std::size_t len, std::size_t& n) override {
    const LinkStatus s = in_.write(buf, len, n);
    if (n > 0) (void)(gcs_ ? rec_.log_gcs_tx(clock_.now_ns(), buf, n) : rec_.log_fcu_tx(clock_.now_ns(), buf, n));
    return s;
  }

 private:
  FcuLink& in_;
  FlightRecorder& rec_;
  const rt::Clock& clock_;
  bool gcs_;
};

}  // namespace kestrel::hal::flightlog
