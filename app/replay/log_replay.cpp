#include "app/replay/log_replay.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <vector>

#include "app/core/app_recorder.h"
#include "app/core/application.h"
#include "hal/flightlog/replay_hal.h"
#include "hal/mavlink/tlog.h"

namespace kestrel::app::replay {
namespace {

namespace fl = kestrel::hal::flightlog;

// The app's clock in a replay. With the live run's clock reads in the log (kAppClock): returns
// them in order and, at each read, applies every input record logged before the next read
// (the live app consumed them between the two). Without them (quantized mode): virtual time
// that applies every record up to the end of a minor frame when the executive sleeps until its
// release. Before arm(): t0, applying nothing (constructors read the clock before recording).
class ReplayClock final : public rt::Clock {
 public:
  ReplayClock(std::int64_t t0, fl::ReplayHal& hal, std::vector<std::int64_t> reads)
      : t_(t0), hal_(hal), reads_(std::move(reads)) {}
  void arm() { armed_ = true; }
  bool exact() const { return !reads_.empty(); }
  std::size_t reads_left() const { return reads_.size() - next_; }
  std::int64_t now_ns() const override {
    if (!armed_ || reads_.empty()) return t_;
    if (next_ < reads_.size()) {
      t_ = reads_[next_++];
      if (next_ < reads_.size()) hal_.advance_to(reads_[next_]);
      else hal_.advance_to(INT64_MAX);
    }
    return t_;
  }
  void sleep_until_ns(std::int64_t t) override {
    if (!reads_.empty()) return;  // exact mode: the next read says when the live loop woke up
    if (t > t_) t_ = t;
    if (armed_) hal_.advance_to(t_ + static_cast<std::int64_t>(kMinorUs) * rt::kNsPerUs - 1);
  }

 private:
  mutable std::int64_t t_;
  fl::ReplayHal& hal_;
  std::vector<std::int64_t> reads_;
  mutable std::size_t next_ = 0;
  bool armed_ = false;
};

struct Output {
  std::uint16_t type;
  std::int64_t t_ns;
  std::vector<std::uint8_t> bytes;
};

struct Sink {
  Application* app = nullptr;
  std::vector<Output> outputs;
  std::FILE* setpoints = nullptr;
  std::FILE* tracks = nullptr;
  std::uint64_t setpoint_lines = 0, track_lines = 0;
};

void on_output(void* ctx, std::uint16_t type, std::int64_t t_ns, const std::uint8_t* p, std::size_t n) {
  Sink& s = *static_cast<Sink*>(ctx);
  s.outputs.push_back(Output{type, t_ns, std::vector<std::uint8_t>(p, p + n)});
  const Application& a = *s.app;
  if (type == to_u16(AppRecordType::kAppSetpoint)) {
    const algo::Setpoint& sp = a.setpoint();
    std::fprintf(s.setpoints, "%lld,%s,%d,%s,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                 static_cast<long long>(t_ns), algo::to_string(sp.state), static_cast<int>(sp.mode),
                 algo::to_string(sp.reason), sp.target_id, sp.accel_ned.x(), sp.accel_ned.y(), sp.accel_ned.z(),
                 sp.vel_ned.x(), sp.vel_ned.y(), sp.vel_ned.z(), sp.yaw_rad, sp.yaw_rate_rps);
    ++s.setpoint_lines;
  } else if (type == to_u16(AppRecordType::kAppVision)) {
    const auto& cam = a.pipeline().camera();
    for (const auto& t : a.vision().tracks.tracks) {
      if (!t.good || !cam.valid()) continue;
      const Eigen::Vector2d tl = cam.project({t.box.x0, t.box.y0});
      const Eigen::Vector2d br = cam.project({t.box.x1, t.box.y1});
      std::fprintf(s.tracks, "%llu,%u,%.3f,%.3f,%.3f,%.3f,%.4f,-1,-1,-1\n",
                   static_cast<unsigned long long>(a.vision_frame_seq()), t.id, tl.x(), tl.y(), br.x() - tl.x(),
                   br.y() - tl.y(), static_cast<double>(t.inlier_ratio));
      ++s.track_lines;
    }
  }
}

// App-level inputs of the live run, made again at the read they were logged after.
void on_app_record(void* ctx, const fl::RecordView& v) {
  auto& app = *static_cast<Application*>(ctx);
  if (v.type != to_u16(AppRecordType::kAppRequest) || v.len != 1) return;
  if (v.payload[0] == kAppRequestEngage) app.engage(v.t_ns);
  else if (v.payload[0] == kAppRequestDisengage) app.disengage(v.t_ns);
}

// The replayed bytes equal the recorded ones (a damaged log: the recorded ones are a prefix).
bool same_bytes(const std::vector<std::uint8_t>& rec, const std::vector<std::uint8_t>& rep, bool damaged) {
  const std::size_t n = rec.size() < rep.size() ? rec.size() : rep.size();
  return (n == 0 || std::memcmp(rec.data(), rep.data(), n) == 0) &&
         (damaged ? rep.size() >= rec.size() : rep.size() == rec.size());
}

bool mkdirs(const std::string& p) {  // host-side output folders (not the loop)
  std::error_code ec;
  std::filesystem::create_directories(p, ec);
  return !ec;
}

// What the pre-scan found about the log's files, for the warnings.
struct LogShape {
  bool start_missing = false;  // the configuration came from a rotated file's preamble
  bool restarted = false;      // a second run's configuration record was found
  std::string problems;        // missing middle files, several recordings mixed
};

// Files of one recording are numbered consecutively and share the session id.
void check_files(const std::vector<fl::FileHeader>& h, const std::vector<std::string>& names, LogShape& shape) {
  for (std::size_t i = 1; i < h.size() && i < names.size(); ++i) {
    if (h[i].session_id != h[i - 1].session_id && !shape.restarted) {
      shape.problems += "two recordings are mixed in this folder (" + names[i - 1] + " and " + names[i] +
                        " have different session ids): replay one recording's files only\n";
    } else if (h[i].file_seq != h[i - 1].file_seq + 1) {
      shape.problems += "file(s) missing in the middle of the log: " + names[i - 1] + " (file " +
                        std::to_string(h[i - 1].file_seq) + ") is followed by file " + std::to_string(h[i].file_seq) +
                        ": the replay is not exact after it\n";
    }
  }
}

// Pre-scan (the replay HAL reads the log again): the first kAppConfig record and the clock
// reads recorded after it.
bool scan_log(const std::string& log, RecordedConfig& rc, std::vector<std::int64_t>& reads, LogShape& shape,
              std::string& err) {
  fl::LogSequence seq;
  if (!seq.open(log, err)) return false;
  fl::RecordView v;
  bool have_cfg = false;
  for (;;) {
    const fl::ReadStatus s = seq.next(v);
    if (s == fl::ReadStatus::kEnd) check_files(seq.headers(), seq.files(), shape);
    if (s == fl::ReadStatus::kOk) {
      if (have_cfg && v.type == to_u16(AppRecordType::kAppConfig) && (v.flags & fl::kRecordFlagPreamble) == 0 &&
          !shape.restarted) {
        shape.restarted = true;  // a run's own configuration record: another recording starts here
        shape.problems += "two recordings are mixed in this log (a second run starts in file " +
                          std::to_string(seq.headers().empty() ? 0 : seq.headers().back().file_seq) +
                          "): replay one recording's files only\n";
      }
      if (!have_cfg && v.type == to_u16(AppRecordType::kAppConfig)) {
        if (!decode_config_record(v.payload, v.len, rc, err)) return false;
        have_cfg = true;
        shape.start_missing = (v.flags & fl::kRecordFlagPreamble) != 0;
      } else if (v.type == to_u16(AppRecordType::kAppClock)) {
        reads.push_back(v.t_ns);
      }
      continue;
    }
    if (s == fl::ReadStatus::kCorrupt || s == fl::ReadStatus::kTornTail) continue;
    if (s == fl::ReadStatus::kEnd && have_cfg) return true;
    if (s == fl::ReadStatus::kEnd) {
      err = "no readable configuration record in " + log +
            " (the start of the flight is missing: rotated out, damaged, or not recorded by kestrel's Application)";
    } else {
      err = log + ": " + (seq.error().empty() ? std::string(fl::to_string(s)) : seq.error());
    }
    return false;
  }
}

}  // namespace

int run_log_replay(const LogReplayOptions& o, LogReplayResult& r, std::string& err) {
  r = LogReplayResult{};
  RecordedConfig rc;
  std::vector<std::int64_t> reads;
  LogShape shape;
  if (!scan_log(o.log, rc, reads, shape, err)) return 1;
  auto hal = std::make_unique<fl::ReplayHal>();
  if (!hal->open(o.log, err)) return 1;
  if (!mkdirs(o.out_dir)) {
    err = "cannot create output folder " + o.out_dir;
    return 3;
  }
  r.setpoints_path = o.out_dir + "/setpoints.csv";
  r.tracks_path = o.out_dir + "/tracks.txt";
  r.summary_path = o.out_dir + "/summary.json";
  Sink sink;
  sink.setpoints = std::fopen(r.setpoints_path.c_str(), "w");
  sink.tracks = std::fopen(r.tracks_path.c_str(), "w");
  if (!sink.setpoints || !sink.tracks) {
    if (sink.setpoints) std::fclose(sink.setpoints);
    if (sink.tracks) std::fclose(sink.tracks);
    err = "cannot write in " + o.out_dir;
    return 3;
  }
  std::fprintf(sink.setpoints, "t_ns,state,mode,reason,target_id,ax,ay,az,vx,vy,vz,yaw_rad,yaw_rate_rps\n");

  ReplayClock clock(rc.t0_ns, *hal, std::move(reads));
  AppHal h;
  h.camera = &hal->camera();
  h.fcu_link = (rc.hal_flags & kHalFcuLink) ? &hal->fcu() : nullptr;
  h.gcs_link = (rc.hal_flags & kHalGcsLink) ? &hal->gcs() : nullptr;
  h.imu = (rc.hal_flags & kHalImu) ? &hal->imu() : nullptr;
  h.rangefinder = (rc.hal_flags & kHalRangefinder) ? &hal->rangefinder() : nullptr;
  h.clock = &clock;
  // The live executive read task costs from its own clock (not in the log): so must this one,
  // or its cost reads would consume the recorded loop-clock reads.
  static rt::ThreadCpuClock cost_clock;
  if (rc.hal_flags & kHalCostClock) h.cost_clock = &cost_clock;
  // Same for the .tlog: FcuProtocol stamps every logged frame with a loop-clock read. The replay's
  // tlog is never written out (when full, appends fail; the reads happen all the same).
  static hal::mavlink::TlogWriter tlog;
  if (rc.hal_flags & kHalTlog) h.tlog = &tlog;
  h.on_output = &on_output;
  h.output_ctx = &sink;
  auto app = std::make_unique<Application>(rc.cfg, h);
  sink.app = app.get();
  hal->set_app_record_hook(&on_app_record, app.get());
  clock.arm();
  if (!app->init(err)) {
    std::fclose(sink.setpoints);
    std::fclose(sink.tracks);
    err = "replay: the recorded configuration does not initialize (" + err +
          "); was the log recorded by another build? Replay it with the build that recorded it";
    return 1;
  }
  rt::Executive& ex = app->executive();
  std::int64_t t_next = 0;
  r.exact_clock = clock.exact();
  while (clock.exact() ? clock.reads_left() > 0 : hal->next_time(t_next)) {
    (void)ex.run_minor_frame();
    ++r.minor_frames;
  }
  r.frames_skipped = ex.totals().frames_skipped;
  std::fclose(sink.setpoints);
  std::fclose(sink.tracks);

  // ---- compare with what the live run recorded ----
  const fl::ReaderStats ls = hal->log_stats();
  r.records_ok = ls.ok;
  r.records_corrupt = ls.corrupt;
  r.torn_tails = ls.torn;
  r.skipped_bytes = ls.skipped_bytes;
  r.frames_in_log = hal->frames();
  r.frames_missing = hal->frames_missing();
  r.frames_processed = app->counters().frames;
  r.setpoints = sink.setpoint_lines;
  r.track_lines = sink.track_lines;
  std::vector<const fl::RecordedOutput*> rec;
  for (const auto& x : hal->recorded_outputs())
    if (x.type == to_u16(AppRecordType::kAppVision) || x.type == to_u16(AppRecordType::kAppSetpoint)) rec.push_back(&x);
  r.outputs_recorded = rec.size();
  r.outputs_replayed = sink.outputs.size();
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const bool same = i < sink.outputs.size() && sink.outputs[i].type == rec[i]->type &&
                      sink.outputs[i].t_ns == rec[i]->t_ns && sink.outputs[i].bytes == rec[i]->payload;
    if (same) {
      ++r.outputs_identical;
    } else if (r.first_mismatch < 0) {
      r.first_mismatch = static_cast<std::int64_t>(i);
      char b[256];
      if (i < sink.outputs.size()) {
        const auto& x = sink.outputs[i];
        std::size_t k = 0;
        while (k < x.bytes.size() && k < rec[i]->payload.size() && x.bytes[k] == rec[i]->payload[k]) ++k;
        std::snprintf(b, sizeof b, "output #%zu: recorded type 0x%x t %lld (%zu bytes), replayed type 0x%x t %lld (%zu bytes), "
                      "first differing byte %zu", i, rec[i]->type, static_cast<long long>(rec[i]->t_ns),
                      rec[i]->payload.size(), x.type, static_cast<long long>(x.t_ns), x.bytes.size(), k);
      } else {
        std::snprintf(b, sizeof b, "output #%zu: recorded type 0x%x t %lld, not replayed", i, rec[i]->type,
                      static_cast<long long>(rec[i]->t_ns));
      }
      r.mismatch_detail = b;
    }
  }
  const bool damaged = r.records_corrupt > 0 || r.torn_tails > 0;
  // Intact log: the same number of outputs; damaged: every output that survived in the log.
  r.outputs_match = r.first_mismatch < 0 && (damaged || r.outputs_replayed == r.outputs_recorded);
  const auto& tx_rec = hal->recorded_fcu_tx();
  const auto& tx_rep = hal->fcu().written();
  r.fcu_tx_recorded = tx_rec.size();
  r.fcu_tx_replayed = tx_rep.size();
  r.fcu_tx_match = same_bytes(tx_rec, tx_rep, damaged);
  r.gcs_tx_recorded = hal->recorded_gcs_tx().size();
  r.gcs_tx_replayed = hal->gcs().written().size();
  r.gcs_tx_match = same_bytes(hal->recorded_gcs_tx(), hal->gcs().written(), damaged);

  if (rc.signed_link)
    r.warnings += "the run signed its MAVLink (gcs.signing_key); the key is not in the log, so the replay does not "
                  "sign and verify: FCU bytes and signed commands differ\n";
  if (shape.start_missing)
    r.warnings += "the start of the flight is missing (rotated out or lost): replayed from the first surviving "
                  "file with the recorded configuration; the outputs cannot match the recording\n";
  r.warnings += shape.problems;
  if (r.torn_tails > 0)
    r.warnings += "log has a torn tail (power loss while writing): the incomplete last record was skipped, "
                  "the intact part was replayed\n";
  if (r.records_corrupt > 0)
    r.warnings += std::to_string(r.records_corrupt) + " corrupt record(s) skipped (" +
                  std::to_string(r.skipped_bytes) + " bytes): outputs after them may differ\n";
  if (r.frames_missing > 0)
    r.warnings += std::to_string(r.frames_missing) +
                  " frame(s) were decimated by the recorder (no pixels): the replay is not exact\n";
  std::uint64_t dropped = 0;
  for (const auto& x : hal->recorded_outputs())
    if (x.type == to_u16(AppRecordType::kAppRecorderDrops) && x.payload.size() == sizeof dropped)
      std::memcpy(&dropped, x.payload.data(), sizeof dropped);
  r.recorder_dropped = dropped;
  if (dropped > 0)
    r.warnings += "the recorder dropped " + std::to_string(dropped) +
                  " record(s) (ring full) during the flight: the replay diverges after the first drop\n";
  if (!r.exact_clock)
    r.warnings += "the log has no clock reads: replayed with time quantized to minor frames (exact only for a "
                  "log recorded in virtual time)\n";
  if (hal->bad_payloads() > 0)
    r.warnings += std::to_string(hal->bad_payloads()) + " record(s) with an undecodable payload ignored\n";
  if (!r.outputs_match && r.first_mismatch >= 0)
    r.warnings += "replayed outputs differ from the recorded ones from output #" + std::to_string(r.first_mismatch) +
                  " on (a different build or dropped records): " + r.mismatch_detail + "\n";

  std::FILE* f = std::fopen(r.summary_path.c_str(), "w");
  if (!f) {
    err = "cannot write " + r.summary_path;
    return 3;
  }
  std::fprintf(f,
               "{\n  \"log\": {\"files\": %zu, \"records_ok\": %llu, \"records_corrupt\": %llu, \"torn_tails\": %llu, "
               "\"skipped_bytes\": %llu, \"recorder_dropped\": %llu},\n"
               "  \"frames\": {\"in_log\": %llu, \"decimated\": %llu, \"processed\": %llu, \"minor_frames\": %llu, "
               "\"skipped\": %llu},\n  \"clock\": \"%s\",\n"
               "  \"outputs\": {\"recorded\": %llu, \"replayed\": %llu, \"identical\": %llu, \"first_mismatch\": %lld, "
               "\"match\": %s},\n"
               "  \"fcu_tx\": {\"recorded_bytes\": %llu, \"replayed_bytes\": %llu, \"match\": %s},\n"
               "  \"setpoints\": %llu,\n  \"track_lines\": %llu,\n"
               "  \"counters\": {\"frontend_rejects\": %llu, \"setpoints_sent\": %llu, \"holds\": %llu, "
               "\"commands\": %llu}\n}\n",
               hal->sequence().files().size(), static_cast<unsigned long long>(r.records_ok),
               static_cast<unsigned long long>(r.records_corrupt), static_cast<unsigned long long>(r.torn_tails),
               static_cast<unsigned long long>(r.skipped_bytes), static_cast<unsigned long long>(r.recorder_dropped),
               static_cast<unsigned long long>(r.frames_in_log),
               static_cast<unsigned long long>(r.frames_missing), static_cast<unsigned long long>(r.frames_processed),
               static_cast<unsigned long long>(r.minor_frames), static_cast<unsigned long long>(r.frames_skipped),
               r.exact_clock ? "recorded reads" : "quantized to minor frames",
               static_cast<unsigned long long>(r.outputs_recorded),
               static_cast<unsigned long long>(r.outputs_replayed), static_cast<unsigned long long>(r.outputs_identical),
               static_cast<long long>(r.first_mismatch), r.outputs_match ? "true" : "false",
               static_cast<unsigned long long>(r.fcu_tx_recorded), static_cast<unsigned long long>(r.fcu_tx_replayed),
               r.fcu_tx_match ? "true" : "false", static_cast<unsigned long long>(r.setpoints),
               static_cast<unsigned long long>(r.track_lines),
               static_cast<unsigned long long>(app->counters().frontend_rejects),
               static_cast<unsigned long long>(app->counters().setpoints),
               static_cast<unsigned long long>(app->counters().holds),
               static_cast<unsigned long long>(app->counters().commands));
  std::fclose(f);
  return 0;
}

}  // namespace kestrel::app::replay

int kestrel_replay_log_main(const std::string& log, const std::string& out, std::string& err) {
  using namespace kestrel::app::replay;
  LogReplayOptions o;
  o.log = log;
  o.out_dir = out;
  LogReplayResult r;
  const int rc = run_log_replay(o, r, err);
  if (rc != 0) return rc;
  std::size_t b = 0;
  while (b < r.warnings.size()) {
    const std::size_t e = r.warnings.find('\n', b);
    std::fprintf(stderr, "kestrel-replay: warning: %s\n", r.warnings.substr(b, e - b).c_str());
    b = e == std::string::npos ? r.warnings.size() : e + 1;
  }
  std::printf("records: %llu ok, %llu corrupt, %llu torn\nframes: %llu processed (%llu in log, %llu decimated)\n"
              "outputs: %llu recorded, %llu replayed, %llu identical -> %s\nfcu bytes: %llu recorded, %llu replayed -> %s\n"
              "setpoints: %s\ntracks: %s\nsummary: %s\n",
              static_cast<unsigned long long>(r.records_ok), static_cast<unsigned long long>(r.records_corrupt),
              static_cast<unsigned long long>(r.torn_tails), static_cast<unsigned long long>(r.frames_processed),
              static_cast<unsigned long long>(r.frames_in_log), static_cast<unsigned long long>(r.frames_missing),
              static_cast<unsigned long long>(r.outputs_recorded), static_cast<unsigned long long>(r.outputs_replayed),
              static_cast<unsigned long long>(r.outputs_identical), r.outputs_match ? "MATCH" : "DIFFER",
              static_cast<unsigned long long>(r.fcu_tx_recorded), static_cast<unsigned long long>(r.fcu_tx_replayed),
              r.fcu_tx_match ? "MATCH" : "DIFFER", r.setpoints_path.c_str(), r.tracks_path.c_str(),
              r.summary_path.c_str());
  return 0;
}
