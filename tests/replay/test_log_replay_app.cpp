// The Application's flight recorder and kestrel-replay --log end to end: the Application runs
// in virtual time on the app rig (drifting texture + a moving textured target, MAVLink
// autopilot fake, board rangefinder) with the recorder on; the log is replayed twice through
// the replay HAL; both replays must write byte-identical outputs, and their outputs (tracks,
// selection, setpoints as app records, and every FCU byte) must equal what the live run
// recorded. A torn log replays its intact part with a clear message; an unreadable one fails.
// Also in real time (POSIX clock) and with every other input the outputs depend on: external
// engage/disengage requests, tuned gains, non-default keys, a ground station's link.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "app/replay/log_replay.h"
#include "hal/flightlog/log_reader.h"
#include "tests/app/app_rig.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel;

namespace {

std::string tmpdir(const std::string& tag) {
  const std::string d = "/tmp/kestrel_logapp_" + std::to_string(::getpid()) + "_" + tag;
  (void)std::system(("rm -rf '" + d + "'").c_str());
  ::mkdir(d.c_str(), 0755);
  return d;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Recorded {
  std::string dir;
  std::uint64_t frames = 0, setpoints = 0;
  std::uint64_t dropped = 0, written = 0, logged = 0, frames_stored = 0;
  std::size_t good_tracks_seen = 0;
  bool engaged = false;
};

// Records `seconds` of the Application on the rig into a fresh folder.
Recorded record(const std::string& tag, double seconds, bool tlog = false) {
  Recorded r;
  r.dir = tmpdir(tag);
  test::AppRigOptions o;
  o.record_dir = r.dir + "/log";
  o.tlog = tlog;
  test::AppRig rig(o);
  REQUIRE(rig.ok);
  INFO(rig.err);
  for (int i = 0; i < static_cast<int>(seconds * 10); ++i) {
    rig.run_s(0.1);
    for (const auto& t : rig.app->vision().tracks.tracks) r.good_tracks_seen += t.good ? 1 : 0;
    r.engaged = r.engaged || rig.app->follow_status().state != algo::FollowState::kIdle;
  }
  REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  const auto st = rig.app->recorder()->stats();
  r.frames = rig.app->counters().frames;
  r.setpoints = rig.app->counters().setpoints;
  r.dropped = st.records_dropped;
  r.written = st.records_written;
  r.logged = st.records_logged;
  r.frames_stored = st.frames_stored;
  return r;
}

}  // namespace

TEST_CASE("log replay: a recorded Application run replays bit-identically and matches the recording") {
  const Recorded rec = record("full", 4.0);
  REQUIRE(rec.frames >= 110);
  REQUIRE(rec.dropped == 0);
  REQUIRE(rec.written == rec.logged);  // everything committed reached the file
  REQUIRE(rec.frames_stored == rec.frames);
  // The run is not trivial: the target became a good track and the controller was engaged.
  CHECK(rec.good_tracks_seen > 0);
  CHECK(rec.engaged);

  app::replay::LogReplayResult a, b;
  std::string err;
  REQUIRE(app::replay::run_log_replay({rec.dir + "/log", rec.dir + "/replay_a"}, a, err) == 0);
  INFO(err);
  REQUIRE(app::replay::run_log_replay({rec.dir + "/log", rec.dir + "/replay_b"}, b, err) == 0);
  INFO(a.warnings);

  // Two replays: byte-identical files.
  for (const char* f : {"setpoints.csv", "tracks.txt", "summary.json"}) {
    const std::string fa = slurp(rec.dir + "/replay_a/" + f), fb = slurp(rec.dir + "/replay_b/" + f);
    INFO(f);
    REQUIRE(!fa.empty());
    REQUIRE(fa == fb);
  }
  // Replay == recording: every app record (tracks, selection, setpoints) and every FCU byte.
  REQUIRE(a.records_corrupt == 0);
  REQUIRE(a.torn_tails == 0);
  REQUIRE(a.frames_processed == rec.frames);
  REQUIRE(a.outputs_recorded >= 2 * rec.frames);  // a vision record per frame + a setpoint per control step
  REQUIRE(a.first_mismatch == -1);
  REQUIRE(a.outputs_identical == a.outputs_recorded);
  REQUIRE(a.outputs_replayed == a.outputs_recorded);
  REQUIRE(a.outputs_match);
  REQUIRE(a.fcu_tx_recorded > 1000);
  REQUIRE(a.fcu_tx_match);
  REQUIRE(a.setpoints > 0);
  CHECK(a.track_lines > 0);
  REQUIRE(a.warnings.empty());

  // The command line: the same replay, exit 0, "MATCH", and the same bytes as the library run.
  const std::string cmd = std::string(KESTREL_EXE_PREFIX) + " " + KESTREL_REPLAY_EXE + " --log " + rec.dir +
                          "/log --out " + rec.dir + "/replay_cli > " + rec.dir + "/cli.txt 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string cli = slurp(rec.dir + "/cli.txt");
  INFO(cli);
  REQUIRE(cli.find("identical -> MATCH") != std::string::npos);
  REQUIRE(slurp(rec.dir + "/replay_cli/setpoints.csv") == slurp(rec.dir + "/replay_a/setpoints.csv"));
  const std::string bad = std::string(KESTREL_EXE_PREFIX) + " " + KESTREL_REPLAY_EXE + " --log " + rec.dir +
                          "/nothing.klog --out " + rec.dir + "/replay_cli2 > /dev/null 2>&1";
  REQUIRE(WEXITSTATUS(std::system(bad.c_str())) == 1);
}

TEST_CASE("log replay: a torn log replays its intact part with a message; an unreadable log fails") {
  const Recorded rec = record("torn", 2.0);
  std::vector<std::string> files;
  std::string err;
  REQUIRE(hal::flightlog::list_log_files(rec.dir + "/log", files, err));
  REQUIRE(files.size() == 1);
  const std::string whole = slurp(files[0]);
  // Power loss in the middle of the last 40 % of the log: the tail is cut inside a record.
  const std::size_t cut = whole.size() * 6 / 10 + 13;
  {
    std::ofstream f(rec.dir + "/torn.klog", std::ios::binary);
    f.write(whole.data(), static_cast<std::streamsize>(cut));
  }
  app::replay::LogReplayResult t;
  REQUIRE(app::replay::run_log_replay({rec.dir + "/torn.klog", rec.dir + "/replay_torn"}, t, err) == 0);
  INFO(t.warnings);
  REQUIRE(t.torn_tails == 1);
  REQUIRE(t.warnings.find("torn tail") != std::string::npos);
  REQUIRE(t.outputs_recorded > 20);
  REQUIRE(t.first_mismatch == -1);  // every output that survived is reproduced
  REQUIRE(t.outputs_identical == t.outputs_recorded);
  REQUIRE(t.outputs_match);
  REQUIRE(t.fcu_tx_match);
  REQUIRE(t.frames_processed < rec.frames);

  // A corrupt byte in the middle: that record is skipped, the rest read on, a clear warning.
  {
    std::string bad = whole;
    bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x5a);
    std::ofstream f(rec.dir + "/corrupt.klog", std::ios::binary);
    f.write(bad.data(), static_cast<std::streamsize>(bad.size()));
  }
  app::replay::LogReplayResult c;
  REQUIRE(app::replay::run_log_replay({rec.dir + "/corrupt.klog", rec.dir + "/replay_corrupt"}, c, err) == 0);
  REQUIRE(c.records_corrupt >= 1);
  REQUIRE(c.warnings.find("corrupt") != std::string::npos);

  // Nothing readable: only the file header and a few bytes (no configuration record).
  {
    std::ofstream f(rec.dir + "/stub.klog", std::ios::binary);
    f.write(whole.data(), 40);
  }
  app::replay::LogReplayResult s;
  err.clear();
  REQUIRE(app::replay::run_log_replay({rec.dir + "/stub.klog", rec.dir + "/replay_stub"}, s, err) == 1);
  REQUIRE(err.find("no readable configuration record") != std::string::npos);
  // Not a log at all.
  {
    std::ofstream f(rec.dir + "/junk.klog", std::ios::binary);
    f << "this is not a flight log, just text that is long enough to hold a header";
  }
  err.clear();
  REQUIRE(app::replay::run_log_replay({rec.dir + "/junk.klog", rec.dir + "/replay_junk"}, s, err) == 1);
  REQUIRE(!err.empty());
  err.clear();
  REQUIRE(app::replay::run_log_replay({rec.dir + "/missing.klog", rec.dir + "/replay_missing"}, s, err) == 1);
  REQUIRE(!err.empty());
}

TEST_CASE("recording: rotation bounds the log; a log whose start was rotated out or decimated is reported") {
  const std::string d = tmpdir("rotate");
  {
    test::AppRigOptions o;
    o.record_dir = d + "/log";
    o.max_file_mib = 2;  // ~300 kB per 640x480 grey frame: a new file every ~6 frames
    o.max_files = 3;
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    rig.run_s(2.0);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
    REQUIRE(rig.app->recorder()->stats().files_deleted > 0);
  }
  std::vector<std::string> files;
  std::string err;
  REQUIRE(hal::flightlog::list_log_files(d + "/log", files, err));
  REQUIRE(files.size() <= 3);
  for (const auto& f : files) {
    struct stat st {};
    REQUIRE(::stat(f.c_str(), &st) == 0);
    REQUIRE(st.st_size <= (2 << 20));
  }
  // Every rotated file carries the configuration record: the surviving files replay, and the
  // replay says the start is missing.
  app::replay::LogReplayResult r;
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay"}, r, err) == 0);
  INFO(r.warnings);
  REQUIRE(r.warnings.find("start of the flight is missing") != std::string::npos);
  REQUIRE(r.frames_processed > 0);
  for (const auto& f : files) {
    hal::flightlog::LogReader lr;
    REQUIRE(lr.open(f) == hal::flightlog::ReadStatus::kOk);
    hal::flightlog::RecordView v;
    bool cfg = false;
    while (lr.next(v) == hal::flightlog::ReadStatus::kOk && !cfg) cfg = v.type == app::to_u16(app::AppRecordType::kAppConfig);
    INFO(f);
    REQUIRE(cfg);
  }

  // Frames decimated: the replay runs and says it is not exact.
  test::AppRigOptions o;
  o.record_dir = d + "/dec";
  o.frame_decimation = 3;
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    rig.run_s(1.0);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  REQUIRE(app::replay::run_log_replay({d + "/dec", d + "/replay_dec"}, r, err) == 0);
  REQUIRE(r.frames_missing > 0);
  REQUIRE(r.warnings.find("decimated") != std::string::npos);

  // A ring too small for a slow disk (1 MiB; the writer takes 20 ms per 16 KiB): records are
  // dropped, counted, logged, and the replay says its result cannot be exact.
  test::AppRigOptions sm;
  sm.record_dir = d + "/small";
  sm.ring_mib = 1;
  sm.flush_kib = 16;
  sm.slow_writer_ms = 20;
  std::uint64_t dropped = 0;
  {
    test::AppRig rig(sm);
    REQUIRE(rig.ok);
    rig.run_s(2.0);
    dropped = rig.app->recorder()->stats().records_dropped;
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  REQUIRE(dropped > 0);
  REQUIRE(app::replay::run_log_replay({d + "/small", d + "/replay_small"}, r, err) == 0);
  REQUIRE(r.recorder_dropped > 0);
  REQUIRE(r.recorder_dropped <= dropped);
  REQUIRE(r.warnings.find("dropped") != std::string::npos);
}

TEST_CASE("recording: the loop with the recorder on runs allocation-free after init") {
  const std::string d = tmpdir("alloc");
  test::AppRigOptions o;
  o.record_dir = d + "/log";
  test::AppRig rig(o);
  REQUIRE(rig.ok);
  rig.run_s(1.0);  // warm-up: first frames, first file opened
  kestrel::test::AllocGuard guard;
  rig.run_s(2.0);
  const auto n = guard.count();
  guard.disarm();
  REQUIRE(n == 0);
  REQUIRE(rig.app->recorder()->stats().records_dropped == 0);
  REQUIRE(rig.app->recorder()->stats().frames_stored >= 85);
}

TEST_CASE("replay warns about a missing middle file and about two recordings in one folder") {
  const std::string d = tmpdir("gaps");
  test::AppRigOptions o;
  o.record_dir = d + "/log";
  o.max_file_mib = 2;
  o.max_files = 100;
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    rig.run_s(1.5);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  std::vector<std::string> files;
  std::string err;
  REQUIRE(hal::flightlog::list_log_files(d + "/log", files, err));
  REQUIRE(files.size() >= 3);
  app::replay::LogReplayResult r;
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay_all"}, r, err) == 0);
  REQUIRE(r.warnings.find("missing") == std::string::npos);
  REQUIRE(r.warnings.find("mixed") == std::string::npos);
  REQUIRE(r.outputs_match);
  REQUIRE(std::remove(files[1].c_str()) == 0);  // a file in the middle is lost
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay_gap"}, r, err) == 0);
  INFO(r.warnings);
  REQUIRE(r.warnings.find("missing in the middle") != std::string::npos);
  // A second recording into the same folder (numbered after the first one's files).
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    rig.run_s(0.3);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay_mixed"}, r, err) == 0);
  REQUIRE(r.warnings.find("two recordings are mixed") != std::string::npos);
}

TEST_CASE("log replay: exact with the FCU link .tlog on (fcu.tlog)") {
  const Recorded rec = record("tlog", 3.0, /*tlog=*/true);
  REQUIRE(rec.dropped == 0);
  app::replay::LogReplayResult a;
  std::string err;
  REQUIRE(app::replay::run_log_replay({rec.dir + "/log", rec.dir + "/replay"}, a, err) == 0);
  INFO(err << a.warnings);
  REQUIRE(a.outputs_recorded > 0);
  REQUIRE(a.first_mismatch == -1);
  REQUIRE(a.outputs_match);
  REQUIRE(a.fcu_tx_match);
  REQUIRE(a.fcu_tx_replayed == a.fcu_tx_recorded);
}

// The Application on the rig fakes (320x240, .tlog on) with the recorder on, on `clock` until
// `seconds` after init; before_init runs between construction and init(), on_frame after every
// minor frame (time since init). Then the log is replayed.
struct LiveAndReplay {
  bool engaged = false;  // following at some point of the live run
  std::uint64_t dropped = 0;
  int rc = -1;
  std::string err;
  app::replay::LogReplayResult r;
};
LiveAndReplay record_and_replay(const std::string& d, rt::Clock& clock, bool auto_engage, double seconds,
                                const std::function<void()>& before_init,
                                const std::function<void(app::Application&, std::int64_t)>& on_frame) {
  LiveAndReplay out;
  test::MemoryLink link;
  test::RigCamera camera(clock, 320, 240, /*target=*/true);
  test::RigAutopilot ap{link};
  test::RigRangefinder range(clock);
  static hal::mavlink::TlogWriter tlog;
  static int null_fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  app::AppConfig cfg;
  cfg.camera.width = 320;
  cfg.camera.height = 240;
  cfg.auto_engage = auto_engage;
  cfg.recorder.enabled = true;
  cfg.recorder.dir = d + "/log";
  cfg.recorder.sync = false;
  app::apply_mount(cfg);
  app::AppHal h;
  h.camera = &camera;
  h.fcu_link = &link;
  h.clock = &clock;
  h.rangefinder = &range;
  h.tlog = &tlog;
  h.on_recorder = [](void*) {
    if (tlog.size() > 0) (void)tlog.flush(null_fd);
  };
  {
    auto a = std::make_unique<app::Application>(cfg, h);
    before_init();
    std::string err;
    REQUIRE(a->init(err));
    const std::int64_t t0 = clock.now_ns();
    while (clock.now_ns() < t0 + static_cast<std::int64_t>(seconds * 1e9)) {
      ap.step(clock.now_ns());
      (void)a->executive().run_minor_frame();
      on_frame(*a, clock.now_ns() - t0);
      out.engaged = out.engaged || a->follow_status().state != algo::FollowState::kIdle;
    }
    REQUIRE(a->stop_recording() == hal::flightlog::LogStatus::kOk);
    out.dropped = a->recorder()->stats().records_dropped;
  }
  out.rc = app::replay::run_log_replay({d + "/log", d + "/replay"}, out.r, out.err);
  return out;
}

void require_exact(const LiveAndReplay& x) {
  INFO(x.err << x.r.warnings << " fcu tx recorded " << x.r.fcu_tx_recorded << " replayed " << x.r.fcu_tx_replayed);
  REQUIRE(x.rc == 0);
  REQUIRE(x.r.exact_clock);
  REQUIRE(x.r.outputs_recorded > 0);
  REQUIRE(x.r.first_mismatch == -1);
  REQUIRE(x.r.outputs_match);
  REQUIRE(x.r.fcu_tx_match);
  REQUIRE(x.r.fcu_tx_replayed == x.r.fcu_tx_recorded);
}

// The clock moves while the Application is constructed (on a board: buffers, camera, a loaded
// CPU), before init() starts recording. What is scheduled from then on (the heartbeats) must
// follow from recorded reads, or the replay sends its heartbeats in other cycles.
TEST_CASE("log replay: exact when time passes between the Application's construction and init") {
  rt::VirtualClock clock{1'000'000'000};
  const LiveAndReplay x = record_and_replay(
      tmpdir("slow_ctor"), clock, /*auto_engage=*/true, 3.0, [&] { clock.advance_ns(300'000'000); },
      [](app::Application&, std::int64_t) {});
  REQUIRE(x.engaged);
  REQUIRE(x.dropped == 0);
  require_exact(x);
}

// Real time: the loop on the POSIX clock (frames skipped or late as the host allows), following
// engaged and stopped through Application::engage()/disengage() from outside the task table (as
// a test, a bench or a supervisor does). The log must hold every input the loop consumed, those
// requests included, so that its replay reproduces every output and every FCU byte. Timing only
// changes what is recorded, never whether the replay matches: the 16 MiB ring holds the whole
// run even if the writer thread never ran.
TEST_CASE("log replay: a real-time (POSIX clock) run with engage/disengage requests replays exactly") {
  rt::PosixClock clock;
  bool engage_sent = false, disengage_sent = false;
  const LiveAndReplay x = record_and_replay(
      tmpdir("rt_tlog"), clock, /*auto_engage=*/false, 2.0, [] {},
      [&](app::Application& a, std::int64_t t) {
        if (!engage_sent && t > 8 * rt::kNsPerS / 10) {
          a.engage(0);
          engage_sent = true;
        }
        if (!disengage_sent && t > 16 * rt::kNsPerS / 10) {
          a.disengage(0);
          disengage_sent = true;
        }
      });
  REQUIRE(x.engaged);  // the live run followed (setpoints on the wire) between the requests
  REQUIRE(x.dropped == 0);
  require_exact(x);
}

// Gains a ground station tuned in an earlier run (gcs.params_file, loaded at init over the
// YAML) are part of the recorded configuration: the replay runs with the gains the flight used.
TEST_CASE("log replay: exact when gcs.params_file tuned the gains") {
  const std::string d = tmpdir("tuned");
  {
    std::ofstream f(d + "/params.txt");
    f << "KST_HEIGHT_SP 12.5\nKST_K1 0.9\n";
  }
  test::AppRigOptions o;
  o.record_dir = d + "/log";
  o.params_file = d + "/params.txt";
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    REQUIRE(rig.app->follow_params().height.height_sp_m == 12.5f);
    rig.run_s(2.0);
    REQUIRE(rig.app->counters().setpoints > 0);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  app::replay::LogReplayResult r;
  std::string err;
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay"}, r, err) == 0);
  INFO(err << r.warnings);
  REQUIRE(r.outputs_recorded > 0);
  REQUIRE(r.first_mismatch == -1);
  REQUIRE(r.outputs_match);
  REQUIRE(r.fcu_tx_match);
}

// Every key the outputs depend on is in the configuration record: the designated-target
// tracker's, the stop mode, the FCU time sync, the camera component id and who may command.
TEST_CASE("log replay: exact with non-default target, stop-mode, time-sync, camera-id and allow-list keys") {
  const std::string d = tmpdir("keys");
  test::AppRigOptions o;
  o.record_dir = d + "/log";
  o.configure = [](app::AppConfig& c) {
    c.target.min_score = 0.5f;
    c.target.model.learn_rate = 0.2f;
    c.fcu.on_stop_mode = hal::mavlink::StopMode::kPosition;
    c.fcu.time_sync = false;
    c.gcs.camera_component_id = 101;
    c.gcs.allowed_sysids = {1, 42, 255};
    c.gcs.allow_broadcast = true;
  };
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    rig.run_s(2.0);
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  app::replay::LogReplayResult r;
  std::string err;
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay"}, r, err) == 0);
  INFO(err << r.warnings << " fcu tx recorded " << r.fcu_tx_recorded << " replayed " << r.fcu_tx_replayed);
  REQUIRE(r.outputs_recorded > 0);
  REQUIRE(r.outputs_match);
  REQUIRE(r.fcu_tx_match);
  REQUIRE(r.fcu_tx_replayed == r.fcu_tx_recorded);
}

// A ground station on gcs.udp is an input like the FCU: what it sends is forwarded to the
// autopilot, answered, or obeyed (a follow command). Its bytes are recorded (kGcsRx / kGcsTx)
// and fed again by the replay, one live read at a time.
TEST_CASE("log replay: exact with a ground station on the gcs.udp link") {
  namespace mav = hal::mavlink;
  const std::string d = tmpdir("gcs");
  test::AppRigOptions o;
  o.record_dir = d + "/log";
  o.auto_engage = false;
  o.gcs_link = true;
  {
    test::AppRig rig(o);
    REQUIRE(rig.ok);
    mav::LinkEncoder qgc(255, 190);
    std::uint8_t b[mav::kMaxFrameLen];
    auto send = [&](const auto& m) {
      const std::size_t n = qgc.encode(m, b, sizeof b);
      rig.gcs.to_kestrel.insert(rig.gcs.to_kestrel.end(), b, b + n);
    };
    for (int s = 0; s < 3; ++s) {
      mav::Heartbeat hb;
      hb.type = 6;  // MAV_TYPE_GCS: forwarded to the autopilot
      hb.autopilot = 8;
      send(hb);
      if (s == 1) {
        mav::ParamRequestList l;
        l.target_system = 1;
        l.target_component = 100;
        send(l);
        mav::CommandLong c;
        c.command = mav::kMavCmdUser1;  // start following
        c.target_system = 1;
        c.target_component = mav::kMavCompIdOnboardComputer;
        send(c);
      }
      rig.run_s(0.7);
    }
    REQUIRE(rig.app->follow_status().state != algo::FollowState::kIdle);  // the GCS's command was obeyed
    REQUIRE(rig.app->gcs().stats().forwarded_to_fcu >= 3);
    REQUIRE(!rig.gcs.from_kestrel.empty());
    REQUIRE(rig.app->stop_recording() == hal::flightlog::LogStatus::kOk);
  }
  app::replay::LogReplayResult r;
  std::string err;
  REQUIRE(app::replay::run_log_replay({d + "/log", d + "/replay"}, r, err) == 0);
  INFO(err << r.warnings << " fcu tx recorded " << r.fcu_tx_recorded << " replayed " << r.fcu_tx_replayed
           << "; gcs tx recorded " << r.gcs_tx_recorded << " replayed " << r.gcs_tx_replayed);
  REQUIRE(r.outputs_recorded > 0);
  REQUIRE(r.outputs_match);
  REQUIRE(r.fcu_tx_match);
  REQUIRE(r.gcs_tx_recorded > 0);
  REQUIRE(r.gcs_tx_match);
}
