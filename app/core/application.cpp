#include "app/core/application.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "algo/camera/camera_model.h"
#include "algo/select/designation.h"

namespace kestrel::app {
namespace {

using hal::mavlink::FcuStatus;

// Stand-ins for an absent FCU link (video replay) and a missing clock (reported by init()).
class NullLink final : public hal::FcuLink {
 public:
  hal::LinkStatus read(std::uint8_t*, std::size_t, std::size_t& n) override {
    n = 0;
    return hal::LinkStatus::kClosed;
  }
  hal::LinkStatus write(const std::uint8_t*, std::size_t, std::size_t& n) override {
    n = 0;
    return hal::LinkStatus::kClosed;
  }
};
NullLink g_null_link;
rt::VirtualClock g_null_clock;

// Who may command and signing (the gcs section). The signing timestamps need Unix time: the
// offset of the wall clock from Kestrel's clock, taken once here (only with a key, so that a run
// without one stays a function of its inputs).
void security_config(const AppConfig& c, const rt::Clock& clock, hal::mavlink::FcuConfig& f) {
  f.gate.allowed_count = std::min(c.gcs.allowed_sysids.size(), f.gate.allowed_sysids.size());
  for (std::size_t i = 0; i < f.gate.allowed_count; ++i) f.gate.allowed_sysids[i] = static_cast<std::uint8_t>(c.gcs.allowed_sysids[i]);
  f.gate.allow_broadcast = c.gcs.allow_broadcast;
  f.signing.key = c.gcs.key;
  f.signing.require = c.gcs.require_signing;
  f.signing.link_id = static_cast<std::uint8_t>(c.gcs.signing_link_id);
  f.gate.require_signed = f.signing.key.set && f.signing.require;
  if (f.signing.key.set) {
    const auto wall_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch()).count();
    f.unix_offset_us = static_cast<std::int64_t>(wall_us) - clock.now_ns() / rt::kNsPerUs;
  }
}

hal::mavlink::FcuConfig fcu_config(const AppConfig& c, const AppHal& h, const rt::Clock& clock) {
  hal::mavlink::FcuConfig f;
  f.tlog_offset_us = h.tlog_epoch_offset_us;
  security_config(c, clock, f);
  f.system_id = static_cast<std::uint8_t>(c.fcu.system_id);
  f.dry_run = c.fcu.dry_run;
  f.allow_mode_switch = c.fcu.allow_mode_switch;
  f.allow_arm = c.fcu.allow_arm;
  f.time_sync = c.fcu.time_sync;
  return f;
}

hal::mavlink::ModeConfig mode_config(const AppConfig& c) {
  hal::mavlink::ModeConfig m;
  m.allow_mode_switch = c.fcu.allow_mode_switch;
  m.allow_arm = c.fcu.allow_arm;
  m.on_stop = c.fcu.on_stop_mode;
  return m;
}

hal::mavlink::GcsConfig gcs_config(const AppConfig& c) {
  hal::mavlink::GcsConfig g;
  g.camera_component_id = static_cast<std::uint8_t>(c.gcs.camera_component_id);
  g.image_width = static_cast<std::uint16_t>(c.camera.width);
  g.image_height = static_cast<std::uint16_t>(c.camera.height);
  return g;
}

VisionParams vision_params(const AppConfig& c) {
  VisionParams v;
  v.frontend = c.frontend;
  v.tracker = c.tracker;
  v.stationary = c.stationary;
  v.select = c.select;
  v.target = c.target;
  return v;
}

bool finite(const Eigen::Vector3f& v) { return v.allFinite(); }

std::unique_ptr<AppRecorder> make_recorder(const AppConfig& c) {
  if (!c.recorder.enabled) return nullptr;
  auto r = std::make_unique<AppRecorder>(c.recorder);
  // The replay needs the appearance frame the selector saw: keep chroma when re-id is on.
  r->set_frame_colour(c.recorder.frame_colour || c.select.reid_enabled);
  return r;
}

}  // namespace

const std::array<rt::TaskSpec, Application::kTaskCount>& Application::task_table() {
  // One row per task: name, period and phase in minor frames (8333 us), budget, function.
  static constexpr std::array<rt::TaskSpec, kTaskCount> table{{
      {"fcu_rx", 1, 0, 500, &Application::task_fcu_rx},
      {"vision", 4, 0, 6000, &Application::task_vision},
      {"control", 4, 1, 300, &Application::task_control},
      {"fcu_tx", 4, 1, 300, &Application::task_fcu_tx},
      {"health", 120, 2, 200, &Application::task_health},
      {"recorder", 12, 3, 1000, &Application::task_recorder},
  }};
  static_assert(rt::feasible(table, kMinorUs), "Kestrel's task table does not fit its minor frame");
  static_assert(rt::major_frame_length(table) == 120);
  return table;
}

Application::Application(const AppConfig& cfg, const AppHal& hal)
    : cfg_(cfg),
      recorder_(make_recorder(cfg)),
      hal_(recorder_ ? recorder_->wrap(hal) : hal),
      fcu_(hal_.fcu_link ? *hal_.fcu_link : g_null_link, hal_.clock ? *hal_.clock : g_null_clock, fcu_config(cfg, hal, hal_.clock ? *hal_.clock : g_null_clock), hal.tlog),
      mode_(fcu_, mode_config(cfg)),
      gcs_(fcu_, hal_.clock ? *hal_.clock : g_null_clock, gcs_config(cfg), hal_.gcs_link),
      params_(cfg.control),
      param_server_(params_),
      fcu_imu_(fcu_),
      fcu_range_(fcu_),
      vision_(vision_params(cfg)),
      exec_(task_table(), kMinorUs, hal_.clock ? *hal_.clock : g_null_clock, this, hal.cost_clock) {}

bool Application::init(std::string& err) {
  initialized_ = false;
  if (!hal_.clock) {
    err = "no clock bound";
    return false;
  }
  if (!hal_.camera) {
    err = "no camera bound";
    return false;
  }
  if (exec_.status() != rt::Status::kOk) {
    err = "task table rejected by the executive";
    return false;
  }
  algo::CameraIntrinsics k;
  if (!resolve_intrinsics(cfg_, k, err)) return false;
  const hal::CameraInfo info = hal_.camera->info();
  if (info.width > 0 && (info.width != k.width || info.height != k.height)) {
    err = "camera delivers " + std::to_string(info.width) + "x" + std::to_string(info.height) +
          " but the calibration/config is for " + std::to_string(k.width) + "x" + std::to_string(k.height);
    return false;
  }
  if (k.width > kMaxFrameW || k.height > kMaxFrameH) {
    err = "frame size " + std::to_string(k.width) + "x" + std::to_string(k.height) + " exceeds the compiled maximum " +
          std::to_string(kMaxFrameW) + "x" + std::to_string(kMaxFrameH);
    return false;
  }
  const char* why = nullptr;
  if (!vision_.init(k, &why)) {
    err = std::string("vision pipeline: ") + (why ? why : "init failed");
    return false;
  }
  algo::FollowParams fp = cfg_.control;
  // What a ground station tuned (PARAM_SET) in an earlier run overrides the YAML.
  if (!cfg_.gcs.params_file.empty()) {
    if (!params_.load(cfg_.gcs.params_file, err)) return false;
    params_.apply(fp);
    param_writer_.start(cfg_.gcs.params_file, hal_.on_params_write, hal_.hook_ctx);
  }
  gcs_.set_param_server(&param_server_);
  if (follow_.init(fp) != algo::ControlStatus::kOk) {
    err = "control: parameters rejected (gains must be positive, limits positive and finite)";
    return false;
  }
  bgr_.create(k.height, k.width, CV_8UC3);
  if (recorder_ && !recorder_->is_open() && !recorder_->open(0, err)) return false;
  const std::int64_t t0 = hal_.clock->now_ns();  // (the first clock read a log replays)
  if (recorder_) {
    // First record: what a replay needs to rebuild this run (config, intrinsics, t0, devices).
    std::vector<std::uint8_t> c(kMaxConfigRecordBytes);  // init time
    AppConfig recorded = cfg_;
    params_.apply(recorded.control);  // the gains in use: the YAML's, or what params_file tuned
    const std::size_t n = encode_config_record(recorded, k, t0, recorder_->hal_flags(), c.data(), c.size());
    if (n == 0) {
      err = "recorder: configuration record does not fit";
      return false;
    }
    recorder_->log_output(to_u16(AppRecordType::kAppConfig), t0, c.data(), n);
    recorder_->set_file_preamble(to_u16(AppRecordType::kAppConfig), t0, c.data(), n);  // every later file too
  }
  // The periodic messages run from t0 (recorded), not from the construction (not recorded).
  fcu_.start_schedule(t0);
  gcs_.start_schedule(t0);
  exec_.start(t0);
  initialized_ = true;
  return true;
}

hal::flightlog::LogStatus Application::stop_recording() {
  return recorder_ ? recorder_->close() : hal::flightlog::LogStatus::kOk;
}

void Application::emit(AppRecordType type, std::int64_t t_ns, std::size_t n) {
  if (recorder_) recorder_->log_output(to_u16(type), t_ns, out_buf_.data(), n);
  if (hal_.on_output) hal_.on_output(hal_.output_ctx, to_u16(type), t_ns, out_buf_.data(), n);
}

void Application::engage(std::int64_t) { request_.store(kAppRequestEngage, std::memory_order_release); }
void Application::disengage(std::int64_t) { request_.store(kAppRequestDisengage, std::memory_order_release); }

// --- tasks ---------------------------------------------------------------------------------

void Application::task_fcu_rx(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  if (a.hal_.on_fcu_rx) a.hal_.on_fcu_rx(a.hal_.hook_ctx);
  a.fcu_.poll_rx();
  a.gcs_.poll_rx();  // the UDP ground station (non-blocking, bounded)
  a.record_attitude();
  a.handle_commands(a.clock().now_ns());
}

void Application::record_attitude() {
  const algo::Attitude at = attitude_now();
  if (!at.valid) return;
  if (att_hist_n_ > 0 && att_hist_[(att_hist_next_ + kAttHistory - 1) % kAttHistory].t_ns >= at.t_ns) return;
  att_hist_[att_hist_next_] = at;
  att_hist_next_ = (att_hist_next_ + 1) % kAttHistory;
  if (att_hist_n_ < kAttHistory) ++att_hist_n_;
}

// The attitude at t_ns: interpolated between the two samples around it; the newest sample
// (with its own, possibly stale, time) when t_ns is later than all of them; the oldest when
// earlier. Falls back to attitude_now() without history.
algo::Attitude Application::attitude_at(std::int64_t t_ns) const {
  if (att_hist_n_ == 0) return attitude_now();
  const std::size_t first = (att_hist_next_ + kAttHistory - att_hist_n_) % kAttHistory;
  const algo::Attitude& newest = att_hist_[(att_hist_next_ + kAttHistory - 1) % kAttHistory];
  if (t_ns >= newest.t_ns) return newest;
  const algo::Attitude* prev = &att_hist_[first];
  if (t_ns <= prev->t_ns) return *prev;
  for (std::size_t i = 1; i < att_hist_n_; ++i) {
    const algo::Attitude& nx = att_hist_[(first + i) % kAttHistory];
    if (nx.t_ns >= t_ns) {
      const float u = static_cast<float>(t_ns - prev->t_ns) / static_cast<float>(nx.t_ns - prev->t_ns);
      algo::Attitude r = nx;
      r.q_nb = prev->q_nb.slerp(u, nx.q_nb).normalized();
      r.rates_body = prev->rates_body + u * (nx.rates_body - prev->rates_body);
      r.t_ns = t_ns;
      return r;
    }
    prev = &nx;
  }
  return newest;
}

void Application::task_recorder(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  if (a.recorder_) a.recorder_->handover();  // the writer thread does the file I/O
  a.gcs_.flush_udp();  // the UDP ground station's datagrams (socket calls off the FCU tasks)
  // A tuned parameter goes to gcs.params_file through the writer thread (no file I/O here).
  if (a.params_.dirty() && a.param_writer_.offer(a.params_.values())) a.params_.clear_dirty();
  if (a.hal_.on_recorder) a.hal_.on_recorder(a.hal_.hook_ctx);
}

void Application::handle_commands(std::int64_t now) {
  // An engage()/disengage() request is an input like a ground command: logged when taken.
  const std::uint8_t req = request_.exchange(kAppRequestNone, std::memory_order_acq_rel);
  if (req != kAppRequestNone) {
    if (recorder_) recorder_->log_output(to_u16(AppRecordType::kAppRequest), now, &req, 1);
    if (req == kAppRequestEngage) follow_.engage(now);
    else follow_.disengage(now);
  }
  hal::mavlink::GroundCommand c;
  while (fcu_.pop_command(c)) {
    ++counters_.commands;
    switch (c.type) {
      case hal::mavlink::GroundCommandType::kStartFollow:
        if (c.track_id != 0) pending_select_ = {algo::SelectCommand::Kind::kSelectId, c.track_id, cfg_.select.policy};
        follow_.engage(now);
        break;
      case hal::mavlink::GroundCommandType::kStopFollow:
        follow_.disengage(now);
        break;
      case hal::mavlink::GroundCommandType::kSelectTrack:
        pending_select_ = {algo::SelectCommand::Kind::kSelectId, c.track_id, cfg_.select.policy};
        break;
      case hal::mavlink::GroundCommandType::kSelectInBox: {
        // The ground station's box around the target to follow (QGroundControl's drag).
        const std::uint32_t id = track_in_box(c.x01, c.y01, c.x1_01, c.y1_01);
        if (id == 0) {
          (void)fcu_.send_statustext(hal::mavlink::kMavSeverityWarning, "Kestrel: no target in the box");
          break;
        }
        pending_select_ = {algo::SelectCommand::Kind::kSelectId, id, cfg_.select.policy};
        if (c.engage) follow_.engage(now);
        break;
      }
      case hal::mavlink::GroundCommandType::kSelectAtPoint:
        // The image point (0..1) given by the ground station: designated the same way.
        pending_select_ = algo::designate_point_01(vision_.camera(), c.x01, c.y01);
        if (c.engage) follow_.engage(now);
        break;
    }
  }
}

// The good track whose image position (normalized 0..1 of the frame) lies in the box, the one
// nearest its centre if several; else the nearest within kBoxSlack of the box; 0: none.
std::uint32_t Application::track_in_box(float x0, float y0, float x1, float y1) const {
  constexpr float kBoxSlack = 0.05f;
  const auto& cam = vision_.camera();
  if (!cam.valid()) return 0;
  const auto& k = cam.intrinsics();
  const float cx = 0.5f * (x0 + x1), cy = 0.5f * (y0 + y1);
  std::uint32_t best_id = 0;
  float best_out = 1e9f, best_centre = 1e9f;
  for (const auto& tr : vision_.output().tracks.tracks) {
    if (!tr.good) continue;
    const Eigen::Vector2d px = cam.project({tr.pos.x(), tr.pos.y()});
    const float u = static_cast<float>(px.x() / k.width), v = static_cast<float>(px.y() / k.height);
    const float dx = std::max({x0 - u, 0.0f, u - x1}), dy = std::max({y0 - v, 0.0f, v - y1});
    const float out = std::hypot(dx, dy), centre = std::hypot(u - cx, v - cy);
    if (out < best_out - 1e-6f || (std::abs(out - best_out) <= 1e-6f && centre < best_centre)) {
      best_out = out;
      best_centre = centre;
      best_id = tr.id;
    }
  }
  return best_out <= kBoxSlack ? best_id : 0;
}

algo::Attitude Application::attitude_now() const {
  hal::ImuSample s;
  const hal::Imu& imu = hal_.imu ? *hal_.imu : static_cast<const hal::Imu&>(fcu_imu_);
  algo::Attitude a;
  if (imu.latest(s) != hal::SensorStatus::kOk || !s.attitude_valid) return a;
  a.q_nb = Eigen::Quaternionf(s.q_nb[0], s.q_nb[1], s.q_nb[2], s.q_nb[3]);
  a.rates_body = Eigen::Vector3f(s.rates_body_rad_s[0], s.rates_body_rad_s[1], s.rates_body_rad_s[2]);
  a.t_ns = s.t_ns;
  a.valid = a.q_nb.coeffs().allFinite() && std::abs(a.q_nb.norm() - 1.0f) < 0.05f;
  if (a.valid) a.q_nb.normalize();
  return a;
}

algo::HeightSample Application::height_now() const {
  hal::RangeSample r;
  const hal::Rangefinder& rf = hal_.rangefinder ? *hal_.rangefinder : static_cast<const hal::Rangefinder&>(fcu_range_);
  algo::HeightSample h;
  if (rf.latest(r) != hal::SensorStatus::kOk) return h;
  h.height_m = r.distance_m;
  h.t_ns = r.t_ns;
  h.valid = r.valid && std::isfinite(r.distance_m);
  return h;
}

void Application::task_vision(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  ++a.vision_runs_;
  const hal::CameraStatus cs = a.hal_.camera->grab(a.frame_, 0);
  if (cs == hal::CameraStatus::kNoFrame) {
    ++a.counters_.camera_no_frame;
    return;
  }
  if (cs == hal::CameraStatus::kEndOfStream) {
    ++a.counters_.camera_end;
    return;
  }
  if (cs != hal::CameraStatus::kOk) {
    ++a.counters_.camera_errors;
    return;
  }
  const hal::FrameView& f = a.frame_.view();
  const cv::Mat grey(f.height, f.width, CV_8UC1, const_cast<std::uint8_t*>(f.y), static_cast<std::size_t>(f.stride));
  const cv::Mat* appearance = &grey;
  if (a.cfg_.select.reid_enabled && f.stride == f.width && f.width == a.bgr_.cols && f.height == a.bgr_.rows &&
      (f.chroma == hal::ChromaLayout::kI420 || f.chroma == hal::ChromaLayout::kNv12)) {
    // Y, then chroma, contiguous in the frame buffer: one (h * 3/2) x w view.
    const cv::Mat yuv(f.height * 3 / 2, f.width, CV_8UC1, const_cast<std::uint8_t*>(f.y));
    cv::cvtColor(yuv, a.bgr_, f.chroma == hal::ChromaLayout::kI420 ? cv::COLOR_YUV2BGR_I420 : cv::COLOR_YUV2BGR_NV12);
    appearance = &a.bgr_;
  }
  algo::FrontendContext ctx;
  ctx.attitude = a.attitude_at(f.t_ns);  // the attitude when the frame was captured
  ctx.height = a.height_now();
  const auto& lp = a.fcu_.local_position();
  if (lp.valid) {
    ctx.velocity_ned_mps = Eigen::Vector3f(lp.vel_ned_m_s[0], lp.vel_ned_m_s[1], lp.vel_ned_m_s[2]);
    ctx.velocity_valid = finite(ctx.velocity_ned_mps);
  }
  const algo::SelectCommand cmd = a.pending_select_;
  a.pending_select_ = {};
  const VisionOutput& out =
      a.vision_.process(grey, f.t_ns, ctx, appearance, cmd, &a.debug_, a.hal_.profile_now_ns);
  ++a.counters_.frames;
  if (out.frontend_status != algo::FrontendStatus::kOk) ++a.counters_.frontend_rejects;
  if (a.recorder_ || a.hal_.on_output)
    a.emit(AppRecordType::kAppVision, a.clock().now_ns(),
           encode_vision_record(out, a.counters_.frames, f.t_ns, a.out_buf_.data()));
  if (a.cfg_.auto_engage && out.selection.has_target && a.follow_.state() == algo::FollowState::kIdle) {
    a.follow_.engage(f.t_ns);
  }
}

void Application::task_control(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  ++a.control_runs_;
  const std::int64_t now = a.clock().now_ns();
  // The safe point for tuned parameters: between two controller steps.
  if (a.params_.take_changed()) {
    algo::FollowParams p = a.follow_.params();
    a.params_.apply(p);
    if (a.follow_.retune(p) != algo::ControlStatus::kOk) a.params_.read_from(a.follow_.params());
  }
  const VisionOutput& v = a.vision_.output();
  algo::TargetInput target;
  target.track = v.selection.target_ptr();
  target.t_ns = v.tracks.t_ns;
  algo::VelocitySample vel;
  const auto& lp = a.fcu_.local_position();
  if (lp.valid) {
    vel.vel_ned = Eigen::Vector3f(lp.vel_ned_m_s[0], lp.vel_ned_m_s[1], lp.vel_ned_m_s[2]);
    vel.t_ns = lp.t_ns;
    vel.valid = finite(vel.vel_ned);
  }
  // FCU loss stops following (reported by the health task).
  const bool alive = a.fcu_.fcu_alive();
  if (a.was_fcu_alive_ && !alive) {
    ++a.counters_.fcu_losses;
    a.follow_.disengage(now);
  }
  a.was_fcu_alive_ = alive;
  // The target's line of sight is rotated with the attitude at the frame's capture time.
  const algo::Attitude att = target.track != nullptr ? a.attitude_at(target.t_ns) : a.attitude_now();
  const algo::Setpoint& sp = a.follow_.step(target, att, a.height_now(), vel.valid ? &vel : nullptr, now);
  const bool sent = a.send_setpoint(sp);
  // Mode switch / arming while engaged, hand-over (or the hold kept streaming) once stopped.
  const bool engaged = sp.state == algo::FollowState::kAcquire || sp.state == algo::FollowState::kFollow ||
                       sp.state == algo::FollowState::kLost;
  a.mode_.step(now, engaged, sent);
  if (a.recorder_ || a.hal_.on_output)
    a.emit(AppRecordType::kAppSetpoint, now, encode_setpoint_record(sp, a.out_buf_.data()));
}

bool Application::send_setpoint(const algo::Setpoint& sp) {
  // Engaged states command the vehicle. Idle sends nothing, unless following stopped while the
  // autopilot is still in OFFBOARD/GUIDED: then the hold keeps streaming (PX4 would fire its
  // offboard-loss failsafe) until the autopilot is out of it (ModeManager).
  const bool idle = sp.state == algo::FollowState::kIdle;
  if (idle && !mode_.keep_streaming()) return false;
  hal::mavlink::SetpointInput in;
  bool ok = true;
  if (sp.mode == algo::SetpointMode::kAccel && !idle) {
    // With the heading law's yaw rate when it gives one (type_mask 1087), else accel only.
    const bool rate = sp.yaw_rate_valid && std::isfinite(sp.yaw_rate_rps);
    in.mode = rate ? hal::mavlink::SetpointMode::kAccelerationYawRate : hal::mavlink::SetpointMode::kAcceleration;
    for (int i = 0; i < 3; ++i) in.accel_ned_m_s2[i] = sp.accel_ned[i];
    if (rate) in.yaw_rate_rad_s = sp.yaw_rate_rps;
    ok = finite(sp.accel_ned);
  } else {
    // kVelocity, and kHold as zero velocity + zero yaw rate (holds position, type_mask 1479).
    in.mode = hal::mavlink::SetpointMode::kVelocityYawRate;
    const bool hold = sp.mode == algo::SetpointMode::kHold || idle;
    for (int i = 0; i < 3; ++i) in.vel_ned_m_s[i] = hold ? 0.0f : sp.vel_ned[i];
    in.yaw_rate_rad_s = hold ? 0.0f : sp.yaw_rate_rps;
    ok = hold || (finite(sp.vel_ned) && std::isfinite(sp.yaw_rate_rps));
  }
  if (!ok) {  // never a NaN on the wire: the controller guarantees it, this is the last guard
    in = hal::mavlink::SetpointInput{};
    in.mode = hal::mavlink::SetpointMode::kVelocityYawRate;
  }
  ++counters_.setpoints;
  if (sp.mode == algo::SetpointMode::kHold || idle || !ok) ++counters_.holds;
  return fcu_.send_setpoint(in) == FcuStatus::kOk;
}

void Application::task_fcu_tx(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  if (++a.telemetry_div_ >= 3) {  // 10 Hz
    a.telemetry_div_ = 0;
    a.publish_telemetry();
  }
  a.gcs_.step_tx();
  a.fcu_.step_tx();
}

void Application::publish_telemetry() {
  const VisionOutput& v = vision_.output();
  hal::mavlink::TargetImageStatus st;
  const auto& cam = vision_.camera();
  // Tracking, as the camera protocol means it: a selected target that Kestrel follows.
  if (v.selection.has_target && cam.valid() && follow_.state() != algo::FollowState::kIdle) {
    const auto& k = cam.intrinsics();
    auto px = [&](float x, float y) { return cam.project({x, y}); };
    const Eigen::Vector2d c = px(v.selection.target.pos.x(), v.selection.target.pos.y());
    const Eigen::Vector2d tl = px(v.selection.target.box.x0, v.selection.target.box.y0);
    const Eigen::Vector2d br = px(v.selection.target.box.x1, v.selection.target.box.y1);
    st.active = true;
    st.point_x = static_cast<float>(c.x() / k.width);
    st.point_y = static_cast<float>(c.y() / k.height);
    st.top_x = static_cast<float>(tl.x() / k.width);
    st.top_y = static_cast<float>(tl.y() / k.height);
    st.bottom_x = static_cast<float>(br.x() / k.width);
    st.bottom_y = static_cast<float>(br.y() / k.height);
    st.radius = 0.5f * std::abs(st.bottom_x - st.top_x);
  }
  gcs_.update_target(st);  // CAMERA_TRACKING_IMAGE_STATUS from the camera component, as requested
  for (const auto& tr : v.tracks.tracks) {
    if (tr.good) (void)fcu_.publish_track_debug(tr.id, tr.pos.x(), tr.pos.y(), tr.inlier_ratio);
  }
}

void Application::task_health(void* self, const rt::TaskTick&) {
  auto& a = *static_cast<Application*>(self);
  const AppCounters& c = a.counters_;
  AppCounters& r = a.reported_;
  char msg[50];
  if (c.fcu_losses != r.fcu_losses) {
    (void)a.fcu_.send_statustext(3, "Kestrel: FCU link lost, following stopped");
  }
  if (c.camera_errors > r.camera_errors) {
    std::snprintf(msg, sizeof msg, "Kestrel: camera errors %llu", static_cast<unsigned long long>(c.camera_errors));
    (void)a.fcu_.send_statustext(4, msg);
  }
  a.report_refusals();
  const algo::FollowState s = a.follow_.state();
  if (s != a.last_state_) {
    std::snprintf(msg, sizeof msg, "Kestrel: %s (%s)", algo::to_string(s), algo::to_string(a.follow_.status().reason));
    (void)a.fcu_.send_statustext(s == algo::FollowState::kLost || s == algo::FollowState::kHold ? 4 : 6, msg);
    a.last_state_ = s;
  }
  r = c;
  if (a.hal_.on_health) {
    HealthReport h;
    h.progressed = a.vision_runs_ != a.vision_runs_seen_ && a.control_runs_ != a.control_runs_seen_;
    h.state = s;
    h.reason = a.follow_.status().reason;
    h.frames = c.frames;
    a.hal_.on_health(a.hal_.hook_ctx, h);
  }
  a.vision_runs_seen_ = a.vision_runs_;
  a.control_runs_seen_ = a.control_runs_;
}

// Refused commands and frames (CommandGate, signing) go to the log as STATUSTEXT (and so into
// the .tlog): the last refusal and how many since the previous report (STATUSTEXT holds 50
// characters).
void Application::report_refusals() {
  const hal::mavlink::FcuStats& st = fcu_.stats();
  char msg[50];
  if (st.commands_refused != reported_refusals_) {
    const hal::mavlink::CommandRefusal& r = fcu_.last_refusal();
    std::snprintf(msg, sizeof msg, "refused cmd %u from %u: %s (%u)", static_cast<unsigned>(r.command),
                  static_cast<unsigned>(r.sysid), hal::mavlink::to_string(r.verdict),
                  static_cast<unsigned>(st.commands_refused - reported_refusals_));
    (void)fcu_.send_statustext(4, msg);
    reported_refusals_ = st.commands_refused;
  }
  if (st.frames_refused_signing != reported_sig_refusals_) {
    std::snprintf(msg, sizeof msg, "refused %u frames: %s",
                  static_cast<unsigned>(st.frames_refused_signing - reported_sig_refusals_),
                  hal::mavlink::to_string(fcu_.last_signature_refusal()));
    (void)fcu_.send_statustext(4, msg);
    reported_sig_refusals_ = st.frames_refused_signing;
  }
}

}  // namespace kestrel::app
