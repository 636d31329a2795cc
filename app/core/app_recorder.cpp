#include "app/core/app_recorder.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <type_traits>

#include "app/core/application.h"

namespace kestrel::app {
namespace {

using hal::flightlog::put;
using hal::flightlog::get;

void put_v2(std::uint8_t*& p, const Eigen::Vector2f& v) {
  put<float>(p, v.x());
  put<float>(p, v.y());
}
void put_box(std::uint8_t*& p, const algo::Box& b) {
  put<float>(p, b.x0);
  put<float>(p, b.y0);
  put<float>(p, b.x1);
  put<float>(p, b.y1);
}

// Raw bytes of a parameter struct (same build: layouts are checked by the fingerprint).
template <typename T>
void put_raw(std::uint8_t*& p, const T& v) {
  static_assert(!std::is_pointer_v<T>);
  std::memcpy(p, static_cast<const void*>(&v), sizeof(T));
  p += sizeof(T);
}
template <typename T>
void get_raw(const std::uint8_t*& p, T& v) {
  std::memcpy(static_cast<void*>(&v), p, sizeof(T));
  p += sizeof(T);
}

constexpr char kConfigMagic[4] = {'K', 'C', 'F', 'G'};
constexpr std::uint32_t kConfigVersion = 2;
constexpr std::size_t kAllowedSlots = hal::mavlink::CommandGateConfig::kMaxAllowed;

std::uint32_t fnv(std::uint32_t h, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) {
    h ^= static_cast<std::uint8_t>(v >> (8 * i));
    h *= 16777619u;
  }
  return h;
}

std::size_t config_payload_bytes() {
  return 4 + 4 + 4 + 8 + 4 + sizeof(algo::CameraIntrinsics) + 4 * 4 + 3 * 8 + 3 * 8 + 4 * 4 + 4 + sizeof(algo::FollowParams) +
         sizeof(algo::SelectParams) + 4 + sizeof(algo::mtt::TrackerParams) + sizeof(algo::FrontendParams) + sizeof(algo::StationaryParams) +
         sizeof(algo::target::TargetParams) + 4 * 4 + 4 * 4 + kAllowedSlots;
}

}  // namespace

template <typename T>
std::uint32_t fnv_bytes(std::uint32_t h, const T& v) {
  const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    h ^= b[i];
    h *= 16777619u;
  }
  return h;
}

std::uint32_t config_layout_fingerprint() {
  // Sizes, and the bytes of the default parameters (static storage: padding is zero): a field
  // added, removed, moved or retyped by another build changes them, even at the same size.
  static const std::uint32_t fp = [] {
    std::uint32_t h = 2166136261u;
    // std::uint64_t throughout: on 32-bit boards sizeof is 32 bits and a mixed list does not deduce.
    for (std::uint64_t v : std::initializer_list<std::uint64_t>{
             sizeof(algo::CameraIntrinsics), sizeof(algo::FollowParams), alignof(algo::FollowParams),
             sizeof(algo::SelectParams), sizeof(algo::mtt::TrackerParams), sizeof(algo::FrontendParams),
             alignof(algo::FrontendParams), sizeof(algo::StationaryParams), sizeof(algo::target::TargetParams),
             static_cast<std::uint64_t>(kConfigVersion)})
      h = fnv(h, v);
    static const algo::FollowParams follow{};
    static const algo::SelectParams select{};
    static const algo::mtt::TrackerParams tracker{};
    static algo::FrontendParams frontend{};
    frontend.now_ns = nullptr;
    h = fnv_bytes(h, follow);
    h = fnv_bytes(h, select);
    h = fnv_bytes(h, tracker);
    h = fnv_bytes(h, frontend);
    static const algo::StationaryParams stationary{};
    h = fnv_bytes(h, stationary);
    static const algo::target::TargetParams target{};
    h = fnv_bytes(h, target);
    return h;
  }();
  return fp;
}

std::size_t encode_vision_record(const VisionOutput& v, std::uint64_t frame_seq, std::int64_t frame_t_ns,
                                 std::uint8_t* out) {
  std::uint8_t* p = out;
  put<std::uint64_t>(p, frame_seq);
  put<std::int64_t>(p, frame_t_ns);
  put<std::uint8_t>(p, static_cast<std::uint8_t>(v.frontend_status));
  put<std::uint8_t>(p, static_cast<std::uint8_t>(v.tracker_status));
  put<std::uint8_t>(p, v.motion.valid ? 1 : 0);
  put<std::uint8_t>(p, static_cast<std::uint8_t>(v.tracks.tracks.size()));
  put<std::uint32_t>(p, static_cast<std::uint32_t>(v.scan.z.size()));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) put<double>(p, v.motion.H(i, j));
  put<std::int64_t>(p, v.tracks.t_ns);
  for (const auto& t : v.tracks.tracks) {
    put<std::uint32_t>(p, t.id);
    put<std::uint32_t>(p, t.good ? 1 : 0);
    put_v2(p, t.pos);
    put_v2(p, t.vel);
    for (int i = 0; i < 16; ++i) put<float>(p, t.cov.data()[i]);
    put_box(p, t.box);
    put<float>(p, t.inlier_ratio);
    put<float>(p, t.age_s);
    put<float>(p, t.since_update_s);
  }
  const algo::Selection& s = v.selection;
  put<std::uint8_t>(p, static_cast<std::uint8_t>(s.state));
  put<std::uint8_t>(p, static_cast<std::uint8_t>(s.status));
  put<std::uint8_t>(p, s.has_target ? 1 : 0);
  put<std::uint8_t>(p, s.score_valid ? 1 : 0);
  put<std::uint32_t>(p, s.selected_id);
  put<std::uint32_t>(p, s.has_target ? s.target.id : 0);
  put<std::uint32_t>(p, s.candidate_id);
  put<float>(p, s.match_score);
  put<float>(p, s.lost_s);
  return static_cast<std::size_t>(p - out);
}

std::size_t encode_setpoint_record(const algo::Setpoint& sp, std::uint8_t* out) {
  std::uint8_t* p = out;
  put<std::uint8_t>(p, static_cast<std::uint8_t>(sp.state));
  put<std::uint8_t>(p, static_cast<std::uint8_t>(sp.mode));
  put<std::uint8_t>(p, static_cast<std::uint8_t>(sp.reason));
  put<std::uint8_t>(p, static_cast<std::uint8_t>((sp.accel_valid ? 1 : 0) | (sp.vel_valid ? 2 : 0) |
                                                  (sp.yaw_valid ? 4 : 0) | (sp.yaw_rate_valid ? 8 : 0)));
  put<std::uint32_t>(p, sp.target_id);
  put<std::int64_t>(p, sp.t_ns);
  for (int i = 0; i < 3; ++i) put<float>(p, sp.accel_ned[i]);
  for (int i = 0; i < 3; ++i) put<float>(p, sp.vel_ned[i]);
  put<float>(p, sp.yaw_rad);
  put<float>(p, sp.yaw_rate_rps);
  return static_cast<std::size_t>(p - out);
}
static_assert(1 + 1 + 1 + 1 + 4 + 8 + 8 * 4 <= kSetpointRecordBytes);
static_assert(24 + 72 + 8 + 24 == 128 && 4 + 4 + 8 + 8 + 64 + 16 + 12 == 116);

std::size_t encode_config_record(const AppConfig& cfg, const algo::CameraIntrinsics& k, std::int64_t t0_ns,
                                 std::uint32_t hal_flags, std::uint8_t* out, std::size_t cap) {
  if (cap < config_payload_bytes()) return 0;
  std::uint8_t* p = out;
  std::memcpy(p, kConfigMagic, 4);
  p += 4;
  put<std::uint32_t>(p, kConfigVersion);
  put<std::uint32_t>(p, config_layout_fingerprint());
  put<std::int64_t>(p, t0_ns);
  put<std::uint32_t>(p, hal_flags);
  put_raw(p, k);
  put<std::int32_t>(p, static_cast<std::int32_t>(cfg.camera.source));
  put<std::int32_t>(p, cfg.camera.width);
  put<std::int32_t>(p, cfg.camera.height);
  put<std::int32_t>(p, 0);
  put<double>(p, cfg.camera.fps);
  put<double>(p, cfg.camera.hfov_deg);
  put<double>(p, 0.0);
  put<double>(p, cfg.mount.pitch_down_deg);
  put<double>(p, cfg.mount.roll_deg);
  put<double>(p, cfg.mount.yaw_deg);
  put<std::int32_t>(p, cfg.fcu.system_id);
  put<std::int32_t>(p, cfg.fcu.dry_run ? 1 : 0);
  put<std::int32_t>(p, cfg.fcu.allow_mode_switch ? 1 : 0);
  put<std::int32_t>(p, cfg.fcu.allow_arm ? 1 : 0);
  put<std::int32_t>(p, static_cast<std::int32_t>(cfg.rangefinder.source));
  put_raw(p, cfg.control);
  put_raw(p, cfg.select);
  put<std::int32_t>(p, cfg.auto_engage ? 1 : 0);
  put_raw(p, cfg.tracker);
  algo::FrontendParams f = cfg.frontend;
  f.now_ns = nullptr;  // a function address means nothing in another process
  put_raw(p, f);
  put_raw(p, cfg.stationary);
  // Version 2: the other keys the loop's outputs depend on (the signing key is not logged: a
  // signed run's outgoing signatures cannot be replayed).
  put_raw(p, cfg.target);
  put<std::int32_t>(p, static_cast<std::int32_t>(cfg.fcu.on_stop_mode));
  put<std::int32_t>(p, cfg.fcu.time_sync ? 1 : 0);
  put<std::int32_t>(p, cfg.gcs.camera_component_id);
  put<std::int32_t>(p, cfg.gcs.allow_broadcast ? 1 : 0);
  const std::size_t n_allowed = std::min(cfg.gcs.allowed_sysids.size(), kAllowedSlots);
  put<std::int32_t>(p, static_cast<std::int32_t>(n_allowed));
  put<std::int32_t>(p, cfg.gcs.key.set ? 1 : 0);
  put<std::int32_t>(p, cfg.gcs.require_signing ? 1 : 0);
  put<std::int32_t>(p, cfg.gcs.signing_link_id);
  for (std::size_t i = 0; i < kAllowedSlots; ++i)
    put<std::uint8_t>(p, i < n_allowed ? static_cast<std::uint8_t>(cfg.gcs.allowed_sysids[i]) : 0);
  return static_cast<std::size_t>(p - out);
}

bool decode_config_record(const std::uint8_t* in, std::size_t n, RecordedConfig& out, std::string& err) {
  if (n < 16 || std::memcmp(in, kConfigMagic, 4) != 0) {
    err = "not a Kestrel configuration record";
    return false;
  }
  const std::uint8_t* p = in + 4;
  const std::uint32_t version = get<std::uint32_t>(p);
  out.layout = get<std::uint32_t>(p);
  if (version != kConfigVersion || out.layout != config_layout_fingerprint() || n != config_payload_bytes()) {
    char fp[64];
    std::snprintf(fp, sizeof fp, "fingerprint %08x, this build %08x", out.layout, config_layout_fingerprint());
    err = "the log's configuration record was written by a build with other parameter layouts or defaults (version " +
          std::to_string(version) + ", " + std::to_string(n) + " bytes, this build " +
          std::to_string(config_payload_bytes()) + ", " + fp + "): replay the log with the build that recorded it";
    return false;
  }
  AppConfig& c = out.cfg;
  out.t0_ns = get<std::int64_t>(p);
  out.hal_flags = get<std::uint32_t>(p);
  get_raw(p, c.intrinsics);
  c.intrinsics_override = true;
  c.camera.source = static_cast<CameraSource>(get<std::int32_t>(p));
  c.camera.width = get<std::int32_t>(p);
  c.camera.height = get<std::int32_t>(p);
  (void)get<std::int32_t>(p);
  c.camera.fps = get<double>(p);
  c.camera.hfov_deg = get<double>(p);
  (void)get<double>(p);
  c.mount.pitch_down_deg = get<double>(p);
  c.mount.roll_deg = get<double>(p);
  c.mount.yaw_deg = get<double>(p);
  c.fcu.system_id = get<std::int32_t>(p);
  c.fcu.dry_run = get<std::int32_t>(p) != 0;
  c.fcu.allow_mode_switch = get<std::int32_t>(p) != 0;
  c.fcu.allow_arm = get<std::int32_t>(p) != 0;
  c.rangefinder.source = static_cast<RangefinderSource>(get<std::int32_t>(p));
  get_raw(p, c.control);
  get_raw(p, c.select);
  c.auto_engage = get<std::int32_t>(p) != 0;
  get_raw(p, c.tracker);
  get_raw(p, c.frontend);
  get_raw(p, c.stationary);
  get_raw(p, c.target);
  c.fcu.on_stop_mode = static_cast<hal::mavlink::StopMode>(get<std::int32_t>(p));
  c.fcu.time_sync = get<std::int32_t>(p) != 0;
  c.gcs.camera_component_id = get<std::int32_t>(p);
  c.gcs.allow_broadcast = get<std::int32_t>(p) != 0;
  const auto n_allowed = static_cast<std::size_t>(get<std::int32_t>(p));
  out.signed_link = get<std::int32_t>(p) != 0;
  c.gcs.require_signing = get<std::int32_t>(p) != 0;
  c.gcs.signing_link_id = get<std::int32_t>(p);
  c.gcs.allowed_sysids.clear();
  for (std::size_t i = 0; i < kAllowedSlots; ++i) {
    const std::uint8_t id = get<std::uint8_t>(p);
    if (i < n_allowed) c.gcs.allowed_sysids.push_back(id);
  }
  c.frontend.now_ns = nullptr;
  c.recorder.enabled = false;
  return true;
}

// ------------------------------------------------------------------ AppRecorder ---------

AppRecorder::AppRecorder(const RecorderConfigFile& rc)
    : rc_(rc),
      ring_(new std::uint8_t[static_cast<std::size_t>(rc.ring_mib) << 20]),
      ring_bytes_(static_cast<std::size_t>(rc.ring_mib) << 20),
      rec_(ring_.get(), ring_bytes_),
      colour_(rc.frame_colour) {}

AppHal AppRecorder::wrap(const AppHal& hal) {
  AppHal h = hal;
  set_write_hook(hal.on_recorder_write, hal.hook_ctx);
  static rt::VirtualClock null_clock;
  const rt::Clock& clk = hal.clock ? *hal.clock : null_clock;
  hal_flags_ = 0;
  if (hal.camera) {
    cam_ = std::make_unique<hal::flightlog::RecordingCamera>(*hal.camera, rec_, clk);
    h.camera = cam_.get();
  }
  if (hal.fcu_link) {
    link_ = std::make_unique<hal::flightlog::RecordingFcuLink>(*hal.fcu_link, rec_, clk);
    h.fcu_link = link_.get();
    hal_flags_ |= kHalFcuLink;
  }
  if (hal.gcs_link) {
    gcs_link_ = std::make_unique<hal::flightlog::RecordingFcuLink>(*hal.gcs_link, rec_, clk, /*gcs=*/true);
    h.gcs_link = gcs_link_.get();
    hal_flags_ |= kHalGcsLink;
  }
  if (hal.imu) {
    imu_ = std::make_unique<hal::flightlog::RecordingImu>(*hal.imu, rec_, clk);
    h.imu = imu_.get();
    hal_flags_ |= kHalImu;
  }
  if (hal.rangefinder) {
    range_ = std::make_unique<hal::flightlog::RecordingRangefinder>(*hal.rangefinder, rec_, clk);
    h.rangefinder = range_.get();
    hal_flags_ |= kHalRangefinder;
  }
  if (hal.clock) {
    inner_clock_ = hal.clock;
    clock_ = std::make_unique<RecordingClock>(*hal.clock, rec_);
    h.clock = clock_.get();
    if (hal.cost_clock == hal.clock) h.cost_clock = clock_.get();  // cost reads are loop-clock reads
  }
  if (h.cost_clock != nullptr && h.cost_clock != h.clock) hal_flags_ |= kHalCostClock;
  if (hal.tlog != nullptr) hal_flags_ |= kHalTlog;
  return h;
}

bool AppRecorder::open(std::uint64_t session_id, std::string& err) {
  hal::flightlog::RecorderConfig c;
  c.dir = rc_.dir.c_str();
  c.prefix = rc_.prefix.c_str();
  c.max_file_bytes = static_cast<std::uint64_t>(rc_.max_file_mib) << 20;
  c.max_files = static_cast<std::uint32_t>(rc_.max_files);
  c.frame_decimation = static_cast<std::uint32_t>(rc_.frame_decimation);
  c.frame_colour = colour_;
  c.sync_on_flush = rc_.sync;
  c.session_id = session_id != 0 || inner_clock_ == nullptr ? session_id
                                                             : static_cast<std::uint64_t>(inner_clock_->now_ns());
  const hal::flightlog::LogStatus s = rec_.open(c);
  if (s != hal::flightlog::LogStatus::kOk) {
    err = "recorder: cannot open flight log in '" + rc_.dir + "' (" + hal::flightlog::to_string(s) +
          (s == hal::flightlog::LogStatus::kInvalidArgument ? ": ring_mib must be a power of two, prefix without '/'" : "") +
          ")";
    return false;
  }
  stop_.store(false);
  writer_ = std::thread([this] { writer_main(); });
  return true;
}

void AppRecorder::handover() {
  // Dropped records make a replay inexact: say so in the log (the replay reports it). Stamped
  // with the unrecorded clock: a replay has no recorder task reading the loop clock.
  const std::uint64_t drops = rec_.stats().records_dropped;
  if (drops != drops_logged_ && inner_clock_ != nullptr &&
      rec_.log_record(to_u16(AppRecordType::kAppRecorderDrops), inner_clock_->now_ns(), &drops, sizeof drops) ==
          hal::flightlog::LogStatus::kOk)
    drops_logged_ = drops;
  pending_.store(true, std::memory_order_release);
  cv_.notify_one();  // without the mutex: never blocks; a missed wake-up is caught by the timed wait
}

void AppRecorder::writer_main() {
  // Never the loop's real-time class (a thread inherits its creator's policy and priority).
  sched_param sp{};
  sp.sched_priority = 0;
  (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  while (!stop_.load(std::memory_order_acquire)) {
    {
      std::unique_lock<std::mutex> lk(m_);
      cv_.wait_for(lk, std::chrono::milliseconds(50),
                   [this] { return pending_.load(std::memory_order_acquire) || stop_.load(std::memory_order_acquire); });
    }
    pending_.store(false, std::memory_order_relaxed);
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    for (;;) {
      const hal::flightlog::FlushResult r = flush_chunk();
      if (write_hook_ != nullptr && r.bytes > 0) write_hook_(write_hook_ctx_);
      if (!r.more || r.bytes == 0 || stop_.load(std::memory_order_acquire)) break;
    }
  }
}

hal::flightlog::LogStatus AppRecorder::close() {
  if (writer_.joinable()) {
    stop_.store(true, std::memory_order_release);
    cv_.notify_one();
    writer_.join();
  }
  return rec_.is_open() ? rec_.close() : hal::flightlog::LogStatus::kOk;
}

hal::flightlog::FlushResult AppRecorder::flush_chunk() {
  const std::size_t max = static_cast<std::size_t>(rc_.flush_kib) << 10;
  // With fdatasync per FlightRecorder::flush() call, one call (a sync per chunk would cost more
  // than the data). Without: chunks until the byte or the time budget is used. The budget is wall
  // time (CLOCK_MONOTONIC, also in virtual-time runs: the disk is real), never the loop clock
  // (a replay has no recorder: its reads must not be in the log). Only how much is written per
  // run depends on it, never what.
  if (rc_.sync || rc_.flush_us <= 0) return rec_.flush(max);
  constexpr std::size_t kChunk = 128u << 10;
  static const rt::PosixClock wall;
  const std::int64_t t0 = wall.now_ns(), budget = static_cast<std::int64_t>(rc_.flush_us) * 1000;
  hal::flightlog::FlushResult total;
  while (total.bytes < max) {
    const std::size_t want = max - total.bytes < kChunk ? max - total.bytes : kChunk;
    const hal::flightlog::FlushResult r = rec_.flush(want);
    total.bytes += r.bytes;
    total.records += r.records;
    total.more = r.more;
    if (r.status != hal::flightlog::LogStatus::kOk) total.status = r.status;
    if (!r.more || r.bytes == 0 || r.status != hal::flightlog::LogStatus::kOk) break;
    if (wall.now_ns() - t0 >= budget) break;
  }
  return total;
}

}  // namespace kestrel::app
