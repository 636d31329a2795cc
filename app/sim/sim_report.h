// kestrel-sim's recorder and reports (host-only code, runs outside Kestrel's tasks): per-frame
// ground-truth samples (follow error in the normalized virtual image plane, yaw error, paths),
// CLEAR-MOT rows of the simulator's truth against Kestrel's good tracks (scored with
// app/eval's CLEAR-MOT), target-lost accounting, the annotated Y4M video, and at the end
// summary.json (deterministic per seed), timing.json (wall-clock), errors.csv and hand-written
// SVG plots. All vectors are reserved in init() so recording does not allocate in the loop.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "app/core/application.h"
#include "app/eval/mot_metrics.h"
#include "hal/sim/scenario.h"
#include "hal/sim/simulator.h"

namespace kestrel::app::sim {

struct FrameSample {
  double t_s = 0;
  std::uint64_t counter = 0;
  Eigen::Vector2d err = Eigen::Vector2d::Zero();  // eps^v - eps_d (truth)
  bool err_valid = false;
  double yaw_rad = 0;
  double yaw_err = 0;
  bool yaw_valid = false;    // target moving
  bool yaw_counted = false;  // ... and outside the turn exclusion window
  Eigen::Vector3d veh_ned = Eigen::Vector3d::Zero();
  Eigen::Vector2d tgt_ne = Eigen::Vector2d::Zero();
  double tgt_speed = 0, tgt_heading = 0;
  bool in_image = false;
  double visible = 0;
  int state = 0;        // FollowState
  bool tracked = false; // followed and the followed track is on the target (last vision frame)
};

struct RunTotals {
  std::uint64_t heap_after_init = 0;
  bool heap_counter_live = false;
  double wall_s = 0, sim_s = 0;
};

class Recorder {
 public:
  // video: the annotated camera. Piped into ffmpeg as video.mp4 when ffmpeg is on PATH; else
  // video.y4m at half size and half rate (~130 MB a 75 s run); full_video: video.y4m at full
  // size and rate (~1 GB a 75 s run at 640x480, 30 fps).
  bool init(const hal::sim::Scenario& sc, const hal::sim::Simulator& sim, const std::string& out, bool video,
            bool full_video, std::string& err);
  void on_capture(FrameSample s, const hal::sim::FrameTruth& truth, const hal::sim::Renderer& r);
  void on_vision(const Application& app, const hal::sim::Simulator& sim);
  // Writes every output and prints the human summary; returns the process exit code
  // (0 pass, 1 a pass criterion failed).
  int finish(Application& app, hal::sim::Simulator& sim, const RunTotals& tot, const std::string& out);

 private:
  static constexpr std::size_t kRing = 8;
  // Per-frame samples and MOT rows are kept for the first kEvalWindowS of a run only (every
  // bundled scenario is shorter): a long soak's memory stays flat after that, its report's
  // follow/MOT figures cover that window.
  static constexpr double kEvalWindowS = 120;
  struct Slot {
    hal::sim::FrameTruth truth;
    cv::Mat bgr;
    bool used = false;
  };
  void score_followed(const Application& app, const hal::sim::Simulator& sim, const hal::sim::FrameTruth& tr,
                      double t, bool& ok);
  void write_video_frame(const Application& app, const Slot& slot, bool followed_ok);

  const hal::sim::Scenario* sc_ = nullptr;
  std::vector<FrameSample> samples_;
  std::vector<eval::MotRow> gt_rows_, hyp_rows_;
  std::array<Slot, kRing> ring_{};
  std::size_t ring_next_ = 0;
  bool video_ = false;
  std::FILE* y4m_ = nullptr;
  bool y4m_pipe_ = false;   // y4m_ is ffmpeg's stdin (popen)
  int video_scale_ = 1;     // 2: half size
  int video_every_ = 1;     // 2: every other frame
  std::uint64_t video_frames_ = 0;
  std::string video_file_;
  cv::Mat yuv_, canvas_, small_;
  std::vector<char> y4m_buf_;
  double last_heading_ = 0, last_t_ = -1, last_turn_t_ = -1e9;
  bool was_moving_ = false;
  // Lost accounting (per processed vision frame).
  bool acquired_ = false;
  double acquired_at_s_ = -1;
  std::uint64_t vision_frames_ = 0, lost_frames_ = 0, lost_frames_hidden_ = 0;
  std::uint32_t followed_track_ = 0, followed_id_switches_ = 0;
  bool last_tracked_ = false;
  // Designation scenarios (an operator `designate:`, or a switches-to-other criterion): is
  // Kestrel's followed track on another target than the scored (designated) one?
  bool score_other_ = false;
  bool on_other_ = false;
  std::uint64_t other_frames_ = 0;
  std::uint32_t switches_to_other_ = 0;
  double fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
};

}  // namespace kestrel::app::sim
