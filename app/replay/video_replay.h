// kestrel-replay --video: runs the front end, the tracker and track selection (no control) on
// recorded footage and writes, into the output directory,
//   tracks.txt      MOTChallenge rows `frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1`
//                   (pixels, 1-based frames) for every good track; the box is TrackReport::box
//                   (normalized, undistorted) projected to pixels with the camera model; conf is
//                   the track's window inlier ratio
//   annotated.y4m   the input with features (green: static, red: moving), measurements (cyan),
//                   tracks with IDs (yellow; grey while not yet good) and the selected target
//                   (magenta); annotated.mp4 too when `ffmpeg` is on PATH
//   followed.txt    MOTChallenge rows `frame,id,x,y,w,h,1,-1,-1,-1` (pixels) of the followed
//                   target (the selection), one per frame on which there is one
//   summary.json    per-stage timing (median / p99 / max, ms), features, moving features,
//                   measurements and tracks per frame, front-end statuses, parameters used
// Camera: the calibration file (must match the frame size), else the documented default, a
// distortion-free pinhole with `hfov_deg` (65 deg) horizontal field of view centred in the frame
// (algo::intrinsics_from_hfov). dt comes from the Y4M frame rate: frame n (1-based) is at
// t = (n - 1) / fps. Attitude (optional CSV `t_s,qw,qx,qy,qz`, body FRD -> NED, t_s from the
// first frame) is slerped to each frame time. Parameters: module defaults (with the default
// mount, 45 deg down, which gives the front end its nominal "down" when there is no attitude),
// then an app YAML (app/core/app_config.h: `mount:`, `frontend:` and `tracker:` sections), then
// command-line overrides. The tracker's module defaults are used unchanged for footage
// (tests/replay asserts what they reach on the shared clips).
// Outputs are written to `*.partial` names and renamed when complete: after an error nothing
// half-written carries a final name, and the message says so. tracks.txt and annotated.y4m are
// deterministic (bit-identical on the same build); summary.json holds timings, which are not.
#pragma once
#include <cstdio>
#include <string>

#include "app/core/vision_pipeline.h"

namespace kestrel::app::replay {

struct VideoReplayOptions {
  std::string video;
  std::string out_dir;
  std::string calibration;   // optional OpenCV calibration YAML
  std::string attitude_csv;  // optional
  std::string config_yaml;   // optional app config (frontend / tracker sections)
  double hfov_deg = 65.0;
  int max_frames = 0;        // 0: all
  bool write_video = true;
  bool mp4 = true;           // via ffmpeg when on PATH
  int progress = -1;         // -1: when stderr is a TTY, 0 off, 1 on
  // Overrides (< 0: keep).
  int pyramid_levels = -1;
  int lk_window = -1;
  int features = -1;
  double cluster_radius_px = -1;
  double max_speed = -1;
  double max_coast_s = -1;  // tracker good_max_coast_s: how long a track may coast and still be reported
  // Designation as a ground station makes it (algo/select/designation.h), on frame select_frame
  // (1-based): a box (x, y, w, h, pixels) or a point (x, y, pixels).
  bool select_box = false;
  double select_box_px[4] = {0, 0, 0, 0};
  bool select_point = false;
  double select_point_px[2] = {0, 0};
  int select_frame = 1;
};

struct VideoReplayResult {
  int frames = 0;
  int frames_with_tracks = 0;
  int frames_followed = 0;
  std::string tracks_path, followed_path, summary_path, video_path, mp4_path;
};

// 0 on success; otherwise an exit code (1 input error, 3 output error) and `err` says what
// happened, including which outputs were left incomplete.
int run_video_replay(const VideoReplayOptions& o, VideoReplayResult& r, std::string& err);

// Fills `p` from the module defaults, the YAML and the overrides; false + message on a bad YAML.
bool video_params(const VideoReplayOptions& o, VisionParams& p, std::string& err);

}  // namespace kestrel::app::replay
