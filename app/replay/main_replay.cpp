// kestrel-replay: offline replay.
//   kestrel-replay --video clip.y4m [--camera calib.yaml] [--hfov DEG] [--attitude att.csv]
//                  [--config kestrel.yaml] [--pyramid-levels N] [--lk-window N] [--features N]
//                  [--cluster-radius PX] [--max-frames N] [--no-video] [--no-mp4]
//                  [--progress|--no-progress] --out DIR
//     front end + tracker + selection on footage (app/replay/video_replay.h for the outputs).
//   kestrel-replay --log FILE|DIR --out DIR
//     re-runs the application on a flight log (app/replay/log_replay.h).
// Exit: 0 ok, 1 input error (missing/malformed file, unsupported video, calibration mismatch),
// 2 usage error, 3 output error.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/replay/video_replay.h"

namespace {

void usage(FILE* f) {
  std::fprintf(f,
      "usage: kestrel-replay --video CLIP.y4m --out DIR [options]\n"
      "       kestrel-replay --log FILE|DIR --out DIR\n"
      "video options:\n"
      "  --camera FILE        OpenCV calibration YAML (must match the video size)\n"
      "  --hfov DEG           without --camera: distortion-free pinhole with this horizontal\n"
      "                       field of view, principal point at the centre (default 65)\n"
      "  --attitude FILE      CSV t_s,qw,qx,qy,qz (body FRD -> NED; t_s = 0 at the first frame)\n"
      "  --config FILE        Kestrel YAML; its frontend: and tracker: sections are used\n"
      "  --pyramid-levels N   LK pyramid levels (overrides the config)\n"
      "  --lk-window N        LK window side, odd\n"
      "  --features N         features kept alive\n"
      "  --cluster-radius PX  moving-feature cluster radius\n"
      "  --max-speed V        tracker's fastest target, normalized units per second\n"
      "  --max-coast S        tracker: report a track this long without a measurement\n"
      "                       (default 0.15 s, i.e. 1.5 frames at 10 fps)\n"
      "  --select-box X,Y,W,H designate the target to follow by its box (pixels) ...\n"
      "  --select-point X,Y   ... or by a point on it (the track there)\n"
      "  --select-frame K     on frame K (1-based, default 1)\n"
      "  --max-frames N       stop after N frames\n"
      "  --no-video           do not write annotated.y4m / .mp4\n"
      "  --no-mp4             do not run ffmpeg\n"
      "  --progress / --no-progress   progress bar (default: only on a TTY)\n"
      "outputs in DIR: tracks.txt (MOTChallenge, pixels, 1-based frames), followed.txt (the\n"
      "followed target, same format), annotated.y4m[.mp4],\n"
      "summary.json\n");
}

bool to_int(const char* s, int& v) {
  char* e = nullptr;
  const long x = std::strtol(s, &e, 10);
  if (e == s || *e != '\0' || x < 0 || x > 1000000000) return false;
  v = static_cast<int>(x);
  return true;
}
bool to_double(const char* s, double& v) {
  char* e = nullptr;
  v = std::strtod(s, &e);
  return e != s && *e == '\0' && v == v;
}
// n comma-separated finite numbers.
bool to_doubles(const char* s, double* v, int n) {
  const char* p = s;
  for (int i = 0; i < n; ++i) {
    char* e = nullptr;
    v[i] = std::strtod(p, &e);
    if (e == p || !std::isfinite(v[i])) return false;
    if (i + 1 < n) {
      if (*e != ',') return false;
      p = e + 1;
    } else if (*e != '\0') {
      return false;
    }
  }
  return true;
}

}  // namespace

int kestrel_replay_log_main(const std::string& log, const std::string& out, std::string& err);

int main(int argc, char** argv) {
  using namespace kestrel::app::replay;
  VideoReplayOptions o;
  std::string log;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "kestrel-replay: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    auto bad = [&](const char* v) {
      std::fprintf(stderr, "kestrel-replay: bad value '%s' for %s\n", v, a.c_str());
      std::exit(2);
    };
    if (a == "--video") o.video = val();
    else if (a == "--log") log = val();
    else if (a == "--out") o.out_dir = val();
    else if (a == "--camera") o.calibration = val();
    else if (a == "--attitude") o.attitude_csv = val();
    else if (a == "--config") o.config_yaml = val();
    else if (a == "--hfov") { const char* v = val(); if (!to_double(v, o.hfov_deg)) bad(v); }
    else if (a == "--pyramid-levels") { const char* v = val(); if (!to_int(v, o.pyramid_levels)) bad(v); }
    else if (a == "--lk-window") { const char* v = val(); if (!to_int(v, o.lk_window)) bad(v); }
    else if (a == "--features") { const char* v = val(); if (!to_int(v, o.features)) bad(v); }
    else if (a == "--cluster-radius") { const char* v = val(); if (!to_double(v, o.cluster_radius_px)) bad(v); }
    else if (a == "--max-speed") { const char* v = val(); if (!to_double(v, o.max_speed)) bad(v); }
    else if (a == "--max-coast") { const char* v = val(); if (!to_double(v, o.max_coast_s) || o.max_coast_s < 0) bad(v); }
    else if (a == "--select-box") { const char* v = val(); if (!to_doubles(v, o.select_box_px, 4) || !(o.select_box_px[2] > 0) || !(o.select_box_px[3] > 0)) bad(v); o.select_box = true; }
    else if (a == "--select-point") { const char* v = val(); if (!to_doubles(v, o.select_point_px, 2)) bad(v); o.select_point = true; }
    else if (a == "--select-frame") { const char* v = val(); if (!to_int(v, o.select_frame) || o.select_frame < 1) bad(v); }
    else if (a == "--max-frames") { const char* v = val(); if (!to_int(v, o.max_frames)) bad(v); }
    else if (a == "--no-video") o.write_video = false;
    else if (a == "--no-mp4") o.mp4 = false;
    else if (a == "--progress") o.progress = 1;
    else if (a == "--no-progress") o.progress = 0;
    else if (a == "-h" || a == "--help") { usage(stdout); return 0; }
    else {
      std::fprintf(stderr, "kestrel-replay: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (o.out_dir.empty() || (o.video.empty() == log.empty())) {
    std::fprintf(stderr, "kestrel-replay: give --out DIR and exactly one of --video or --log\n");
    usage(stderr);
    return 2;
  }
  std::string err;
  if (!log.empty()) {
    const int rc = kestrel_replay_log_main(log, o.out_dir, err);
    if (rc != 0) std::fprintf(stderr, "kestrel-replay: %s\n", err.c_str());
    return rc;
  }
  VideoReplayResult r;
  const int rc = run_video_replay(o, r, err);
  if (rc != 0) {
    std::fprintf(stderr, "kestrel-replay: %s\n", err.c_str());
    return rc;
  }
  std::printf("frames: %d\nframes_with_tracks: %d\nframes_followed: %d\ntracks: %s\nfollowed: %s\nsummary: %s\n", r.frames,
              r.frames_with_tracks, r.frames_followed, r.tracks_path.c_str(), r.followed_path.c_str(), r.summary_path.c_str());
  if (!r.video_path.empty()) std::printf("annotated: %s\n", r.video_path.c_str());
  if (!r.mp4_path.empty()) std::printf("mp4: %s\n", r.mp4_path.c_str());
  return 0;
}
