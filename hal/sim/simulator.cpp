#include "hal/sim/simulator.h"

#include "hal/mavlink/messages_gcs.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace kestrel::hal::sim {

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kCameraDrop: return "camera_drop";
    case FaultKind::kCameraStall: return "camera_stall";
    case FaultKind::kAttitudeStale: return "attitude_stale";
    case FaultKind::kImuStale: return "imu_stale";
    case FaultKind::kRangeOutliers: return "range_outliers";
    case FaultKind::kRangeDropout: return "range_dropout";
    case FaultKind::kUartLoss: return "uart_loss";
    case FaultKind::kUartCorrupt: return "uart_corrupt";
    case FaultKind::kHeartbeatLoss: return "heartbeat_loss";
    case FaultKind::kTelemetryLoss: return "telemetry_loss";
    case FaultKind::kTargetOcclusion: return "target_occlusion";
    case FaultKind::kExposure: return "exposure";
  }
  return "?";
}

bool designation_command(DesignateAs as, const TargetTruth& tt, const algo::CameraModel& cam, std::uint8_t target_sysid,
                         std::uint8_t camera_compid, mavlink::CommandLong& out) {
  if (!tt.in_front || !tt.in_image || !tt.drawn) return false;
  const auto& k = cam.intrinsics();
  const auto frac = [&](const Eigen::Vector2d& n) {
    const Eigen::Vector2d px = cam.project(n);
    return Eigen::Vector2d(std::clamp(px.x() / k.width, 0.0, 1.0), std::clamp(px.y() / k.height, 0.0, 1.0));
  };
  mavlink::CommandLong c;
  c.target_system = target_sysid;
  c.target_component = camera_compid;
  if (as == DesignateAs::kPoint) {
    const Eigen::Vector2d p = frac(tt.eps_c);
    c.command = mavlink::kMavCmdCameraTrackPoint;
    c.param1 = static_cast<float>(p.x());
    c.param2 = static_cast<float>(p.y());
    c.param3 = 0;  // radius: a click
  } else {
    // The box's four corners through the lens (the drawn box of a distorted image).
    Eigen::Vector2d lo(1, 1), hi(0, 0);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d n((i & 1) ? tt.box_max.x() : tt.box_min.x(), (i & 2) ? tt.box_max.y() : tt.box_min.y());
      const Eigen::Vector2d f = frac(n);
      lo = lo.cwiseMin(f);
      hi = hi.cwiseMax(f);
    }
    c.command = mavlink::kMavCmdCameraTrackRectangle;
    c.param1 = static_cast<float>(lo.x());
    c.param2 = static_cast<float>(lo.y());
    c.param3 = static_cast<float>(hi.x());
    c.param4 = static_cast<float>(hi.y());
  }
  out = c;
  return true;
}

std::int64_t SimClock::now_ns() const { return sim_.now_ns(); }
void SimClock::sleep_until_ns(std::int64_t t_ns) { sim_.advance_to(t_ns); }

bool Simulator::init(const SimConfig& cfg, const char** why) {
  auto fail = [&](const char* w) {
    if (why != nullptr) *why = w;
    return false;
  };
  cfg_ = cfg;
  if (!(cfg.physics_dt_s >= 1e-4 && cfg.physics_dt_s <= 0.01)) return fail("physics_dt_s must be in [0.0001, 0.01]");
  if (!(cfg.camera.fps > 0 && cfg.camera.fps <= 240)) return fail("camera fps must be in (0, 240]");
  if (!(cfg.camera.latency_s >= 0) || !(cfg.camera.jitter_s >= 0)) return fail("camera latency/jitter must be >= 0");
  if (world_.build(cfg.world) != WorldStatus::kOk) return fail("world: bad structure/target/route configuration");
  algo::CameraModel cam;
  if (cam.init(cfg.camera.intrinsics) != algo::CameraStatus::kOk) return fail("camera intrinsics invalid");
  if (renderer_.init(cam, cfg.camera.mount, cfg.camera.noise_sigma, cfg.seed) != algo::CameraStatus::kOk) {
    return fail("renderer init failed");
  }
  t_ns_ = 0;
  t_req_ = 0;
  dt_ns_ = static_cast<std::int64_t>(std::llround(cfg.physics_dt_s * 1e9));
  frame_period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / cfg.camera.fps));
  next_frame_ns_ = 0;
  frame_counter_ = 0;
  VehicleState s0;
  s0.p = cfg.start_pos_ned;
  s0.q_nb = Eigen::Quaterniond(Eigen::AngleAxisd(cfg.start_yaw_rad, Eigen::Vector3d::UnitZ()));
  vehicle_.init(cfg.vehicle, s0, cfg.seed);
  uart_.init(clock_, static_cast<std::int64_t>(cfg.uart_latency_s * 1e9), cfg.uart_baud, cfg.seed);
  uart_.to_fcu().set_faults(cfg.uart_faults);
  uart_.to_companion().set_faults(cfg.uart_faults);
  fcu_.init(cfg.fcu, uart_.fcu(), vehicle_.state(), cfg.seed);
  cam_rng_.reseed(cfg.seed, 601);
  const int w = cfg.camera.intrinsics.width, h = cfg.camera.intrinsics.height;
  for (auto& s : slots_) {
    s.grey.create(h, w, CV_8UC1);
    s.valid = false;
  }
  active_.fill(false);
  fault_value_.fill(0);
  stats_ = SimStats{};
  truth_ = FrameTruth{};
  next_designation_ = 0;
  for (std::size_t i = 1; i < cfg.designations.size(); ++i)
    if (cfg.designations[i].t_s < cfg.designations[i - 1].t_s) return fail("designations must be in time order");
  for (const auto& d : cfg.designations)
    if (d.target >= static_cast<int>(cfg.world.targets.size()) || (d.target < 0 && world_.followed_index() < 0))
      return fail("designation of a target that does not exist (or -1 with no followed target)");
  return true;
}

void Simulator::update_faults() {
  const double t = static_cast<double>(t_ns_) * 1e-9;
  std::array<bool, kFaultKinds> now{};
  std::array<double, kFaultKinds> val{};
  int occl = -1;
  for (const auto& f : cfg_.faults) {
    if (t >= f.start_s && t < f.start_s + f.duration_s) {
      const auto k = static_cast<std::size_t>(f.kind);
      now[k] = true;
      val[k] = std::max(val[k], f.value);
      if (f.kind == FaultKind::kTargetOcclusion) occl = f.target >= 0 ? f.target : world_.followed_index();
    }
  }
  for (std::size_t k = 0; k < kFaultKinds; ++k) {
    if (now[k] && !active_[k]) ++stats_.fault_activations[k];
  }
  active_ = now;
  fault_value_ = val;
  occluded_target_ = occl;
  FcuFaultSwitches& fs = fcu_.faults();
  fs.heartbeat_off = now[static_cast<std::size_t>(FaultKind::kHeartbeatLoss)];
  fs.telemetry_off = now[static_cast<std::size_t>(FaultKind::kTelemetryLoss)];
  fs.attitude_stale = now[static_cast<std::size_t>(FaultKind::kAttitudeStale)];
  fs.imu_stale = now[static_cast<std::size_t>(FaultKind::kImuStale)];
  fs.range_outlier_prob = now[static_cast<std::size_t>(FaultKind::kRangeOutliers)] ? val[static_cast<std::size_t>(FaultKind::kRangeOutliers)] : -1;
  fs.range_dropout_prob = now[static_cast<std::size_t>(FaultKind::kRangeDropout)] ? val[static_cast<std::size_t>(FaultKind::kRangeDropout)] : -1;
  UartFaults uf = cfg_.uart_faults;
  if (now[static_cast<std::size_t>(FaultKind::kUartLoss)]) uf.loss_prob = std::max(uf.loss_prob, val[static_cast<std::size_t>(FaultKind::kUartLoss)]);
  if (now[static_cast<std::size_t>(FaultKind::kUartCorrupt)]) uf.corrupt_prob = std::max(uf.corrupt_prob, val[static_cast<std::size_t>(FaultKind::kUartCorrupt)]);
  uart_.to_fcu().set_faults(uf);
  uart_.to_companion().set_faults(uf);
}

void Simulator::operator_actions() {
  while (next_designation_ < cfg_.designations.size()) {
    const Designation& d = cfg_.designations[next_designation_];
    if (t_ns_ < static_cast<std::int64_t>(std::llround(d.t_s * 1e9))) return;
    ++next_designation_;
    const int ti = d.target >= 0 ? d.target : world_.followed_index();
    mavlink::CommandLong c;
    if (ti >= 0 && static_cast<std::size_t>(ti) < truth_.n_targets &&
        designation_command(d.as, truth_.targets[static_cast<std::size_t>(ti)], renderer_.camera(), cfg_.fcu.sysid,
                            mavlink::kMavCompIdCamera, c)) {
      fcu_.relay_gcs_command(c);
      ++stats_.designations_sent;
    } else {
      ++stats_.designations_skipped;
    }
  }
}

void Simulator::compute_truth(FrameTruth& out) const {
  const VehicleState& s = vehicle_.state();
  out.p_ned = s.p;
  out.v_ned = s.v;
  out.q_nb = s.q_nb;
  out.omega_b = s.omega_b;
  out.n_targets = world_.target_count();
  Eigen::Matrix3d R_nc;
  Eigen::Vector3d c_n;
  renderer_.camera_pose(s.p, s.q_nb, R_nc, c_n);
  const auto& k = renderer_.camera().intrinsics();
  for (std::size_t i = 0; i < out.n_targets; ++i) {
    TargetTruth& tt = out.targets[i];
    const TargetState& ts = world_.target(i);
    const double hgt = world_.config().targets[i].height_m;
    tt.centre_ned = Eigen::Vector3d(ts.pos_ne.x(), ts.pos_ne.y(), -0.5 * hgt);
    tt.vel_ne = ts.vel_ne;
    tt.heading_rad = ts.heading_rad;
    tt.moving = ts.moving;
    tt.drawn = static_cast<int>(i) != occluded_target_;
    const Eigen::Vector3d pc = R_nc.transpose() * (tt.centre_ned - c_n);
    tt.in_front = pc.z() > 0.5;
    tt.in_image = false;
    if (tt.in_front) {
      tt.eps_c = pc.head<2>() / pc.z();
      tt.px = renderer_.camera().project(tt.eps_c);
      tt.in_image = tt.px.x() >= 0 && tt.px.y() >= 0 && tt.px.x() <= k.width - 1 && tt.px.y() <= k.height - 1;
      std::array<Eigen::Vector3d, 8> corners;
      world_.target_box(i).corners(corners);
      tt.box_min = Eigen::Vector2d(1e9, 1e9);
      tt.box_max = Eigen::Vector2d(-1e9, -1e9);
      for (const auto& X : corners) {
        const Eigen::Vector3d q = R_nc.transpose() * (X - c_n);
        if (q.z() <= 0.1) continue;
        const Eigen::Vector2d e = q.head<2>() / q.z();
        tt.box_min = tt.box_min.cwiseMin(e);
        tt.box_max = tt.box_max.cwiseMax(e);
      }
    }
    tt.visible = tt.in_front ? world_.visible_fraction(i, c_n) : 0.0;
    if (!tt.drawn) tt.visible = 0;
  }
}

void Simulator::capture() {
  const std::int64_t t_cap = next_frame_ns_;
  next_frame_ns_ += frame_period_ns_;
  ++frame_counter_;
  const bool stalled = active_[static_cast<std::size_t>(FaultKind::kCameraStall)];
  const bool drop = active_[static_cast<std::size_t>(FaultKind::kCameraDrop)] &&
                    cam_rng_.chance(fault_value_[static_cast<std::size_t>(FaultKind::kCameraDrop)]);
  // The jitter draw happens for every frame so a drop never shifts later random numbers.
  const double jitter = cam_rng_.normal(cfg_.camera.jitter_s);
  truth_.counter = frame_counter_;
  truth_.t_capture_ns = t_cap;
  compute_truth(truth_);
  truth_.dropped = stalled || drop;
  if (truth_.dropped) {
    ++stats_.frames_dropped;
  } else {
    RenderOptions o;
    o.noise_sigma = cfg_.camera.noise_sigma;
    const double t = static_cast<double>(t_cap) * 1e-9;
    o.gain = 1.0 + cfg_.camera.exposure_amp * std::sin(6.283185307179586 * t / cfg_.camera.exposure_period_s);
    if (active_[static_cast<std::size_t>(FaultKind::kExposure)]) o.gain *= fault_value_[static_cast<std::size_t>(FaultKind::kExposure)];
    o.colour = cfg_.colour;
    o.hidden_target = occluded_target_;
    o.antialias = cfg_.camera.antialias;
    if (cfg_.camera.motion_blur) {
      const Eigen::Vector3d& w = vehicle_.state().omega_b;
      const double f = cfg_.camera.intrinsics.fx * cfg_.camera.exposure_time_s;
      const double bx = std::abs(w.z()) * f, by = std::abs(w.y()) * f;
      o.blur_px = static_cast<int>(std::lround(std::max(bx, by)));
      o.blur_vertical = by > bx;
    }
    renderer_.render(world_, vehicle_.state().p, vehicle_.state().q_nb, o);
    // Oldest slot gets the new frame.
    std::size_t k = 0;
    for (std::size_t i = 1; i < kFrameSlots; ++i) {
      if (!slots_[i].valid || (slots_[k].valid && slots_[i].counter < slots_[k].counter)) k = i;
      if (!slots_[k].valid) break;
    }
    Slot& s = slots_[k];
    renderer_.grey().copyTo(s.grey);
    s.counter = frame_counter_;
    s.t_stamp_ns = t_cap + static_cast<std::int64_t>(std::llround(jitter * 1e9));
    s.available_ns = t_cap + static_cast<std::int64_t>(std::llround(cfg_.camera.latency_s * 1e9));
    s.valid = true;
    ++stats_.frames_rendered;
  }
  if (observer_ != nullptr) observer_(observer_ctx_, truth_, renderer_);
}

void Simulator::physics_step() {
  update_faults();
  const double dt = static_cast<double>(dt_ns_) * 1e-9;
  world_.step(static_cast<double>(t_ns_ + dt_ns_) * 1e-9, dt);
  if (!cfg_.designations.empty()) operator_actions();
  fcu_.step(t_ns_, vehicle_.state(), world_);
  vehicle_.step(fcu_.command(vehicle_.state()), dt);
  t_ns_ += dt_ns_;
  ++stats_.physics_steps;
  if (t_ns_ >= next_frame_ns_) capture();
}

void Simulator::advance_to(std::int64_t t_ns) {
  if (t_ns_ == 0 && next_frame_ns_ == 0) capture();  // frame 1 at t = 0
  while (t_ns_ + dt_ns_ <= t_ns) physics_step();
  // The physics stays on its grid; the clock reads t_ns (never before what was asked for).
  if (t_ns > t_req_) t_req_ = t_ns;
}

CameraStatus SimCamera::grab(FrameBuffer& out, std::int64_t timeout_ns) {
  const std::int64_t now = sim_.now_ns();
  const Simulator::Slot* best = nullptr;
  for (const auto& s : sim_.slots_) {
    if (!s.valid || s.available_ns > now || s.counter <= last_counter_) continue;
    if (best == nullptr || s.counter > best->counter) best = &s;
  }
  if (best == nullptr) return timeout_ns > 0 ? CameraStatus::kTimeout : CameraStatus::kNoFrame;
  const int w = best->grey.cols, h = best->grey.rows;
  if (!out.fits(w, h, ChromaLayout::kNone)) return CameraStatus::kBufferTooSmall;
  (void)out.layout(w, h, ChromaLayout::kNone);
  std::memcpy(out.y_mut(), best->grey.data, static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  out.stamp(best->t_stamp_ns, best->counter);
  last_counter_ = best->counter;
  ++delivered_;
  return CameraStatus::kOk;
}

CameraInfo SimCamera::info() const {
  CameraInfo i;
  i.width = sim_.cfg_.camera.intrinsics.width;
  i.height = sim_.cfg_.camera.intrinsics.height;
  i.fps = static_cast<float>(sim_.cfg_.camera.fps);
  i.chroma = ChromaLayout::kNone;
  return i;
}

}  // namespace kestrel::hal::sim
