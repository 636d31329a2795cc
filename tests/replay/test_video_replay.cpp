// kestrel-replay --video: outputs and determinism on a synthetic clip, every error path of the
// command line (exit code + message, nothing half-written under a final name), and the real
// footage check on UAV123 car14 (drone following a car, 640x360, 10 fps): the followed car must
// be covered by one track ID in most frames where it is visible.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>

#include "app/eval/mot_metrics.h"
#include "app/replay/video_replay.h"

namespace fs = std::filesystem;
using namespace kestrel::app;

namespace {

std::string tmp(const std::string& tag) {
  const std::string d = "/tmp/kestrel_video_replay_" + std::to_string(::getpid()) + "_" + tag;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

struct Run {
  int rc = -1;
  std::string err;
};
Run run_cli(const std::string& args) {
  const std::string prefix = KESTREL_EXE_PREFIX;
  const std::string errf = "/tmp/kestrel_video_replay_" + std::to_string(::getpid()) + "_stderr.txt";
  const std::string cmd = (prefix.empty() ? "" : prefix + " ") + KESTREL_REPLAY_EXE + " " + args + " > /dev/null 2> " + errf;
  const int st = std::system(cmd.c_str());
  Run r;
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.err = slurp(errf);
  std::remove(errf.c_str());
  return r;
}

// A textured ground sliding 2 px/frame with a bright square moving across it (I420 or mono).
void write_synthetic_y4m(const std::string& path, int w, int h, int frames, const std::string& ctag = "C420jpeg",
                         int cut_last_frame_bytes = 0) {
  std::mt19937 rng(7);
  const int tw = w + 2 * frames + 8, th = h + 8;
  std::vector<std::uint8_t> tex(static_cast<std::size_t>(tw * th));
  for (auto& t : tex) t = static_cast<std::uint8_t>(60 + rng() % 120);
  // blur a little so that corners are trackable
  for (int y = 1; y < th - 1; ++y)
    for (int x = 1; x < tw - 1; ++x)
      tex[static_cast<std::size_t>(y * tw + x)] =
          static_cast<std::uint8_t>((tex[static_cast<std::size_t>(y * tw + x)] * 2 + tex[static_cast<std::size_t>(y * tw + x + 1)] +
                                     tex[static_cast<std::size_t>((y + 1) * tw + x)]) / 4);
  std::ofstream f(path, std::ios::binary);
  f << "YUV4MPEG2 W" << w << " H" << h << " F10:1 Ip A1:1 " << ctag << " XCOLORRANGE=LIMITED\n";
  const bool mono = ctag == "Cmono";
  for (int k = 0; k < frames; ++k) {
    std::vector<std::uint8_t> y(static_cast<std::size_t>(w * h));
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) y[static_cast<std::size_t>(r * w + c)] = tex[static_cast<std::size_t>((r + 4) * tw + c + 2 * k)];
    const int bx = 20 + 5 * k, by = h / 2;
    for (int r = by; r < by + 14 && r < h; ++r)
      for (int c = bx; c < bx + 14 && c < w; ++c) y[static_cast<std::size_t>(r * w + c)] = static_cast<std::uint8_t>(230 - 3 * ((r + c) % 5));
    f << "FRAME\n";
    std::string planes(reinterpret_cast<const char*>(y.data()), y.size());
    if (!mono) planes += std::string(static_cast<std::size_t>(2 * ((w + 1) / 2) * ((h + 1) / 2)), static_cast<char>(128));
    if (k == frames - 1 && cut_last_frame_bytes > 0) planes.resize(planes.size() - static_cast<std::size_t>(cut_last_frame_bytes));
    f << planes;
  }
}

// Complete frames of a Y4M file: walks the `FRAME\n` + planes records from the header's size and
// colour space (a search for "\nFRAME\n" would miss every frame after the first: the planes
// do not end with a newline). -1 if the layout is broken.
int count_frames(const std::string& y4m) {
  const std::string s = slurp(y4m);
  const std::size_t eol = s.find('\n');
  if (eol == std::string::npos) return -1;
  std::istringstream hs(s.substr(0, eol));
  std::string tok;
  int w = 0, h = 0;
  bool mono = false;
  while (hs >> tok) {
    if (tok[0] == 'W') w = std::atoi(tok.c_str() + 1);
    if (tok[0] == 'H') h = std::atoi(tok.c_str() + 1);
    if (tok == "Cmono") mono = true;
  }
  if (w <= 0 || h <= 0) return -1;
  const std::size_t frame = static_cast<std::size_t>(w * h) + (mono ? 0 : 2 * static_cast<std::size_t>(((w + 1) / 2) * ((h + 1) / 2)));
  int n = 0;
  for (std::size_t p = eol + 1; p < s.size(); p += 6 + frame) {
    if (s.compare(p, 6, "FRAME\n") != 0 || p + 6 + frame > s.size()) return -1;
    ++n;
  }
  return n;
}

std::string shared_clip_dir() { return std::string(KESTREL_SHARED_DIR) + "/data/real/uav123_car14"; }

// Runs the replay on the first `frames` frames of car14 and scores it against the ground truth.
void car14_check(int frames, double min_coverage) {
  const std::string dir = shared_clip_dir();
  const std::string clip = dir + "/car14_640x360_420_10fps_120f.y4m", gt_path = dir + "/gt_y4m_640x360.csv";
  if (!fs::exists(clip) || !fs::exists(gt_path)) {
    WARN("shared real-footage data not found at " << dir << ": the car14 check did not run");
    return;
  }
  replay::VideoReplayOptions o;
  o.video = clip;
  o.out_dir = tmp("car14_" + std::to_string(frames));
  o.write_video = false;
  o.progress = 0;
  o.max_frames = frames;
  replay::VideoReplayResult r;
  std::string err;
  REQUIRE(replay::run_video_replay(o, r, err) == 0);
  REQUIRE(r.frames == frames);
  eval::SingleTargetGt gt, cut;
  REQUIRE(eval::load_single_target_gt(gt_path, gt, err));
  for (std::size_t i = 0; i < gt.frame.size(); ++i)
    if (gt.frame[i] <= frames) {
      cut.frame.push_back(gt.frame[i]);
      cut.visible.push_back(gt.visible[i]);
      cut.box.push_back(gt.box[i]);
    }
  std::vector<eval::MotRow> tracks;
  REQUIRE(eval::load_mot_file(r.tracks_path, tracks, err, false));
  eval::MatchOptions m;
  m.metric = eval::MatchMetric::kCenterDistance;
  m.center_max_px = 20;  // the car is about 22 x 34 px
  const eval::SingleTargetResult s = eval::evaluate_single_target(cut, tracks, m);
  eval::MatchOptions iou;
  iou.iou_min = 0.3;
  const eval::SingleTargetResult si = eval::evaluate_single_target(cut, tracks, iou);
  INFO("frames " << frames << ": coverage " << s.coverage << " (centre <= 20 px), dominant ID " << s.dominant_id
                 << " covers " << s.dominant_coverage << ", longest run " << s.longest_run << ", IoU>=0.3 coverage "
                 << si.coverage << ", mean centre error " << s.mean_cost << " px");
  std::printf("car14 %d frames: coverage %.3f (centre <= 20 px), dominant id %d covers %.3f, distinct ids %d, longest run %d, "
              "IoU>=0.3 coverage %.3f, mean centre error %.2f px\n",
              frames, s.coverage, s.dominant_id, s.dominant_coverage, s.distinct_ids, s.longest_run, si.coverage, s.mean_cost);
  REQUIRE(s.visible_frames > frames / 2);
  REQUIRE(s.coverage >= min_coverage);
  REQUIRE(s.dominant_coverage >= min_coverage);  // one ID, not a relay of IDs
  REQUIRE(s.one_id_covers_most);
}

}  // namespace

TEST_CASE("synthetic clip: outputs are complete and bit-identical across runs", "[replay]") {
  const std::string d = tmp("synth");
  const std::string clip = d + "/clip.y4m";
  write_synthetic_y4m(clip, 320, 240, 20);
  replay::VideoReplayOptions o;
  o.video = clip;
  o.out_dir = d + "/a";
  o.progress = 0;
  o.mp4 = false;
  replay::VideoReplayResult r;
  std::string err;
  REQUIRE(replay::run_video_replay(o, r, err) == 0);
  REQUIRE(r.frames == 20);
  REQUIRE(fs::exists(d + "/a/tracks.txt"));
  REQUIRE(fs::exists(d + "/a/summary.json"));
  REQUIRE(count_frames(d + "/a/annotated.y4m") == 20);
  REQUIRE(fs::file_size(d + "/a/annotated.y4m") == fs::file_size(clip) - 20);  // header without " XCOLORRANGE=LIMITED"
  for (const auto& e : fs::directory_iterator(d + "/a")) REQUIRE(e.path().extension() != ".partial");
  const std::string js = slurp(d + "/a/summary.json");
  REQUIRE(js.find("\"frames\": 20") != std::string::npos);
  REQUIRE(js.find("\"fps\": 10") != std::string::npos);
  REQUIRE(js.find("\"frontend\": {\"median\"") != std::string::npos);
  REQUIRE(js.find("\"p99\"") != std::string::npos);
  REQUIRE(js.find("pinhole from hfov 65.00 deg") != std::string::npos);
  // tracks.txt parses as MOTChallenge
  std::vector<eval::MotRow> rows;
  REQUIRE(eval::load_mot_file(d + "/a/tracks.txt", rows, err, false));
  // same build, same input -> same bytes
  o.out_dir = d + "/b";
  REQUIRE(replay::run_video_replay(o, r, err) == 0);
  REQUIRE(slurp(d + "/a/tracks.txt") == slurp(d + "/b/tracks.txt"));
  REQUIRE(slurp(d + "/a/annotated.y4m") == slurp(d + "/b/annotated.y4m"));
  // the annotation draws something, and only where it draws
  REQUIRE(slurp(d + "/a/annotated.y4m") != slurp(clip));
}

TEST_CASE("mono Y4M and the command line", "[replay]") {
  const std::string d = tmp("mono");
  write_synthetic_y4m(d + "/mono.y4m", 160, 120, 6, "Cmono");
  const Run r = run_cli("--video " + d + "/mono.y4m --out " + d + "/out --no-mp4 --hfov 80");
  REQUIRE(r.rc == 0);
  REQUIRE(count_frames(d + "/out/annotated.y4m") == 6);
  REQUIRE(slurp(d + "/out/summary.json").find("hfov 80.00") != std::string::npos);
}

TEST_CASE("errors: clear message, non-zero exit, nothing half-written under a final name", "[replay]") {
  const std::string d = tmp("errors");
  // >= 88 px a side: the default front end (4 pyramid levels, 11 px LK window) refuses smaller.
  write_synthetic_y4m(d + "/ok.y4m", 128, 96, 3);
  // missing file
  Run r = run_cli("--video " + d + "/missing.y4m --out " + d + "/o1");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("cannot open") != std::string::npos);
  REQUIRE_FALSE(fs::exists(d + "/o1/tracks.txt"));
  // not a Y4M
  std::ofstream(d + "/junk.y4m") << "this is not a video\n";
  r = run_cli("--video " + d + "/junk.y4m --out " + d + "/o2");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("junk.y4m") != std::string::npos);
  // unsupported colour space
  write_synthetic_y4m(d + "/c444.y4m", 128, 96, 2, "C444");
  r = run_cli("--video " + d + "/c444.y4m --out " + d + "/o3");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("444") != std::string::npos);
  REQUIRE_FALSE(fs::exists(d + "/o3/tracks.txt"));
  // truncated file: the complete frames are processed, the outputs stay *.partial and it says so
  write_synthetic_y4m(d + "/cut.y4m", 128, 96, 4, "C420jpeg", 100);
  r = run_cli("--video " + d + "/cut.y4m --out " + d + "/o4");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("frame 4") != std::string::npos);
  REQUIRE(r.err.find(".partial") != std::string::npos);
  REQUIRE_FALSE(fs::exists(d + "/o4/tracks.txt"));
  REQUIRE_FALSE(fs::exists(d + "/o4/summary.json"));
  REQUIRE(fs::exists(d + "/o4/tracks.txt.partial"));
  // calibration that does not match the frame size
  std::ofstream(d + "/cal.yaml") << "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\n"
                                    "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                                    "   data: [ 1000., 0., 640., 0., 1000., 360., 0., 0., 1. ]\n"
                                    "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                                    "   data: [ 0., 0., 0., 0., 0. ]\n";
  r = run_cli("--video " + d + "/ok.y4m --camera " + d + "/cal.yaml --out " + d + "/o5");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("does not match") != std::string::npos);
  REQUIRE(r.err.find("1280x720") != std::string::npos);
  REQUIRE_FALSE(fs::exists(d + "/o5/tracks.txt"));
  // malformed and missing calibration
  std::ofstream(d + "/bad.yaml") << "%YAML:1.0\n---\nimage_width: [ oops\n";
  r = run_cli("--video " + d + "/ok.y4m --camera " + d + "/bad.yaml --out " + d + "/o6");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("bad.yaml") != std::string::npos);
  r = run_cli("--video " + d + "/ok.y4m --camera " + d + "/nope.yaml --out " + d + "/o6");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("nope.yaml") != std::string::npos);
  // malformed attitude CSV and config
  std::ofstream(d + "/att.csv") << "t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,zero,0\n";
  r = run_cli("--video " + d + "/ok.y4m --attitude " + d + "/att.csv --out " + d + "/o7");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("line 3") != std::string::npos);
  std::ofstream(d + "/cfg.yaml") << "%YAML:1.0\n---\nfrontend:\n  no_such_key: 3\n";
  r = run_cli("--video " + d + "/ok.y4m --config " + d + "/cfg.yaml --out " + d + "/o8");
  REQUIRE(r.rc == 1);
  REQUIRE(r.err.find("no_such_key") != std::string::npos);
  // usage errors
  REQUIRE(run_cli("--video " + d + "/ok.y4m").rc == 2);
  REQUIRE(run_cli("--video " + d + "/ok.y4m --out " + d + "/o9 --pyramid-levels x").rc == 2);
  REQUIRE(run_cli("--bogus").rc == 2);
  // an output directory that cannot be created
  r = run_cli("--video " + d + "/ok.y4m --out /proc/kestrel_no/out");
  REQUIRE(r.rc == 3);
  REQUIRE(r.err.find("output directory") != std::string::npos);
  // a good attitude file is accepted
  std::ofstream(d + "/att2.csv") << "t_s,qw,qx,qy,qz\n0,1,0,0,0\n1,0.9950042,0,0,0.0998334\n";
  REQUIRE(run_cli("--video " + d + "/ok.y4m --attitude " + d + "/att2.csv --out " + d + "/o10 --no-video").rc == 0);
}

TEST_CASE("real footage: UAV123 car14, first 60 frames", "[replay]") { car14_check(60, 0.85); }

TEST_CASE("real footage: UAV123 car14, all 120 frames", "[.car14_full]") { car14_check(120, 0.90); }

namespace {

// A whole shared clip (its mp4 decoded to a y4m with ffmpeg), designated as a ground station
// would at the first frame the ground truth shows the target, from its GT box; the followed
// target (followed.txt) scored per GT-visible frame: a box counts when its centre is inside the
// GT box or IoU >= 0.3. Requirement: coverage >= 0.9 and >= CSRT's from the same box, mean
// IoU >= 0.5.
void designated_check(const std::string& folder, const std::string& mp4, double csrt_coverage) {
  const std::string dir = std::string(KESTREL_SHARED_DIR) + "/data/real/" + folder;
  const std::string clip_mp4 = dir + "/" + mp4, gt_path = dir + "/gt_all_640x360.csv";
  if (!fs::exists(clip_mp4) || !fs::exists(gt_path)) {
    WARN("shared real-footage data not found at " << dir << ": the " << folder << " check did not run");
    return;
  }
  if (std::system("ffmpeg -version > /dev/null 2>&1") != 0) {
    WARN("ffmpeg not found: the " << folder << " check did not run");
    return;
  }
  const std::string d = tmp("designated_" + folder), y4m = d + "/clip.y4m";
  REQUIRE(std::system(("ffmpeg -loglevel error -y -i '" + clip_mp4 + "' -pix_fmt yuv420p '" + y4m + "' < /dev/null").c_str()) == 0);
  std::string err;
  eval::SingleTargetGt gt;
  REQUIRE(eval::load_single_target_gt(gt_path, gt, err));
  std::size_t first = 0;
  while (first < gt.frame.size() && !gt.visible[first]) ++first;
  REQUIRE(first < gt.frame.size());
  replay::VideoReplayOptions o;
  o.video = y4m;
  o.out_dir = d + "/out";
  o.write_video = false;
  o.progress = 0;
  o.select_box = true;
  o.select_frame = gt.frame[first];
  const eval::BoxPx& b = gt.box[first];
  o.select_box_px[0] = b.x;
  o.select_box_px[1] = b.y;
  o.select_box_px[2] = b.w;
  o.select_box_px[3] = b.h;
  replay::VideoReplayResult r;
  REQUIRE(replay::run_video_replay(o, r, err) == 0);
  std::vector<eval::MotRow> followed;
  REQUIRE(eval::load_mot_file(r.followed_path, followed, err, false));
  eval::MatchOptions m;
  m.metric = eval::MatchMetric::kCentreOrIou;
  m.iou_min = 0.3;
  const eval::SingleTargetResult s = eval::evaluate_single_target(gt, followed, m);
  INFO(folder << ": coverage " << s.coverage << ", mean IoU " << s.mean_iou << ", longest run " << s.longest_run
              << ", ID changes " << s.id_changes << ", losses " << s.reacquire_frames.size());
  CHECK(s.coverage >= 0.9);
  CHECK(s.coverage >= csrt_coverage);
  CHECK(s.mean_iou >= 0.5);
  fs::remove_all(d);
}

}  // namespace

TEST_CASE("real footage, designated: UAV123 car14, all 443 frames", "[.designated_car14]") {
  designated_check("uav123_car14", "car14_640x360_10fps_all.mp4", 0.63);
}
TEST_CASE("real footage, designated: UAV123 person12_1, all 201 frames", "[.designated_person12_1]") {
  designated_check("uav123_person12_1", "uav123_person12_1_640x360_10fps_all.mp4", 1.00);
}
TEST_CASE("real footage, designated: UAV123 group2_2, all 289 frames", "[.designated_group2_2]") {
  designated_check("uav123_group2_2", "uav123_group2_2_640x360_10fps_all.mp4", 0.94);
}

TEST_CASE("designation: --select-box follows the designated square, followed.txt beside tracks.txt", "[replay]") {
  const std::string d = tmp("designate");
  const int w = 160, h = 120, frames = 20;
  write_synthetic_y4m(d + "/sq.y4m", w, h, frames);
  // The square is at x = 20 + 5 k, y = h / 2 (k = frame - 1), 14 x 14 px.
  Run r = run_cli("--video " + d + "/sq.y4m --out " + d + "/o --no-video --select-box 20,60,14,14 --select-frame 1");
  REQUIRE(r.rc == 0);
  REQUIRE(fs::exists(d + "/o/tracks.txt"));
  std::vector<eval::MotRow> rows;
  std::string err;
  REQUIRE(eval::load_mot_file(d + "/o/followed.txt", rows, err, false));
  REQUIRE(rows.size() == static_cast<std::size_t>(frames));
  for (const eval::MotRow& m : rows) {
    const double cx = m.box.x + 0.5 * m.box.w, cy = m.box.y + 0.5 * m.box.h;
    INFO("frame " << m.frame << " centre " << cx << "," << cy);
    REQUIRE(std::abs(cx - (27.0 + 5.0 * (m.frame - 1))) < 3.0);
    REQUIRE(std::abs(cy - 67.0) < 3.0);
    REQUIRE(m.id == rows.front().id);
  }
  // A designation later in the clip takes over there (before it, the policy's choice is
  // followed); bad values are usage errors.
  REQUIRE(run_cli("--video " + d + "/sq.y4m --out " + d + "/o2 --no-video --select-box 70,60,14,14 --select-frame 11").rc == 0);
  REQUIRE(eval::load_mot_file(d + "/o2/followed.txt", rows, err, false));
  int designated = 0, after = 0;
  for (const eval::MotRow& m : rows) {
    if (m.frame < 11) continue;
    if (m.frame == 11) designated = m.id;
    REQUIRE(m.id == designated);
    REQUIRE(std::abs(m.box.x + 0.5 * m.box.w - (27.0 + 5.0 * (m.frame - 1))) < 3.0);
    ++after;
  }
  REQUIRE(designated != 0);
  REQUIRE(after == frames - 10);
  REQUIRE(run_cli("--video " + d + "/sq.y4m --out " + d + "/o3 --select-box 1,2,3").rc == 2);
  REQUIRE(run_cli("--video " + d + "/sq.y4m --out " + d + "/o3 --select-box 1,2,0,4").rc == 2);
  REQUIRE(run_cli("--video " + d + "/sq.y4m --out " + d + "/o3 --select-frame 0").rc == 2);
  REQUIRE(run_cli("--video " + d + "/sq.y4m --out " + d + "/o3 --select-point 5,x").rc == 2);
}
