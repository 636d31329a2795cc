// kestrel-bench target: cost per frame of the designated target's appearance model
// (algo/target: DesignatedTarget::measure + after_step with its R-RANSAC tracker, i.e. the
// predicted-window search at three scales, the stored-template check and the template update)
// against OpenCV's cv::TrackerMIL (video module) started from the same box, on the same
// synthetic frames, interleaved frame by frame, thread CPU time. Scene: a textured ground
// sliding 3 px/frame under a textured target (40 x 60 px at 640x360, twice that at 1280x720)
// that walks 2 px/frame against it.
//   --json       one JSON object per resolution, then a totals line
//   --frames N   timed frames per resolution (default 100)
//   --seed N     scene seed (default 1)
// Target (issue 23): model median <= 2 ms per frame at 640x360.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "algo/camera/camera_model.h"
#include "algo/mtt/tracker.h"
#include "algo/select/designation.h"
#include "algo/target/designated_target.h"
#include "app/bench/bench.h"

namespace kestrel::bench {
namespace {

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

struct Result {
  int w = 0, h = 0;
  double model_med = 0, model_p99 = 0, mil_med = 0, mil_p99 = 0;
  int measured = 0;  // frames on which the model measured its track (it kept the target)
};

Result run(int w, int h, int frames, std::uint32_t seed) {
  const int s = w / 640;
  std::mt19937 rng(seed);
  cv::Mat ground(h + 16, w + 3 * (frames + 2) + 16, CV_8UC1), obj(60 * s, 40 * s, CV_8UC1);
  for (int y = 0; y < ground.rows; ++y)
    for (int x = 0; x < ground.cols; ++x) ground.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(60 + rng() % 80);
  for (int y = 0; y < obj.rows; ++y)
    for (int x = 0; x < obj.cols; ++x) obj.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(rng() % 256);
  cv::GaussianBlur(ground, ground, cv::Size(5, 5), 1.5);
  cv::GaussianBlur(obj, obj, cv::Size(5, 5), 1.5);
  const auto frame_at = [&](int k, cv::Mat& grey, cv::Mat& bgr, cv::Rect& r) {
    ground(cv::Rect(3 * k, 8, w, h)).copyTo(grey);
    r = cv::Rect(w / 4 + 2 * k * s / 2, h / 2 - obj.rows / 2, obj.cols, obj.rows);
    obj.copyTo(grey(r));
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  };
  algo::CameraModel cam;
  (void)cam.init(algo::intrinsics_from_hfov(w, h, 65.0));
  auto tracker = std::make_unique<algo::mtt::Tracker>(algo::mtt::TrackerParams{});
  algo::target::DesignatedTarget dt;
  (void)dt.init(algo::target::TargetParams{}, cam);
  algo::TrackList tracks;
  algo::MeasurementScan scan;
  algo::FrameMotion motion;
  cv::Mat grey, bgr;
  cv::Rect r;
  frame_at(0, grey, bgr, r);
  (void)tracker->step(scan, motion, tracks);
  (void)dt.after_step(bgr, *tracker, tracks, algo::designate_box_px(cam, r.x, r.y, r.width, r.height), 0);
  cv::Ptr<cv::TrackerMIL> mil = cv::TrackerMIL::create();
  mil->init(bgr, r);
  Series model, milt;
  int measured = 0;
  for (int k = 1; k <= frames; ++k) {
    frame_at(k, grey, bgr, r);
    const std::int64_t t = static_cast<std::int64_t>(k) * 100000000;
    scan.t_ns = t;
    motion.t_ns = t;
    motion.valid = true;
    // The ground moved 3 px left: H in normalized coordinates.
    motion.H = Eigen::Matrix3d::Identity();
    motion.H(0, 2) = -3.0 / cam.intrinsics().fx;
    const double t0 = thread_cpu_ms();
    const algo::Measurement* m = dt.measure(bgr, motion, tracks, t);  // BGR: as the pipeline gives it
    const double t1 = thread_cpu_ms();
    (void)tracker->step(scan, motion, tracks, m);
    const double t2 = thread_cpu_ms();
    (void)dt.after_step(bgr, *tracker, tracks, algo::SelectCommand{}, t);
    const double t3 = thread_cpu_ms();
    model.add((t1 - t0) + (t3 - t2));
    if (dt.status().measured) ++measured;
    cv::Rect mr;
    const double u0 = thread_cpu_ms();
    (void)mil->update(bgr, mr);
    milt.add(thread_cpu_ms() - u0);
  }
  Result res;
  res.w = w;
  res.h = h;
  res.model_med = model.q(0.5);
  res.model_p99 = model.q(0.99);
  res.mil_med = milt.q(0.5);
  res.mil_p99 = milt.q(0.99);
  res.measured = measured;
  return res;
}

int bench_target(int argc, char** argv) {
  bool json = false;
  int frames = 100;
  std::uint32_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::max(2, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = static_cast<std::uint32_t>(std::atoi(argv[++i]));
  }
  const Result a = run(640, 360, frames, seed), b = run(1280, 720, frames, seed);
  for (const Result& r : {a, b}) {
    if (json)
      std::printf("{\"bench\":\"target\",\"width\":%d,\"height\":%d,\"frames\":%d,\"model_median_ms\":%.4f,"
                  "\"model_p99_ms\":%.4f,\"mil_median_ms\":%.4f,\"mil_p99_ms\":%.4f,\"mil_over_model\":%.2f,\"model_measured_frames\":%d}\n",
                  r.w, r.h, frames, r.model_med, r.model_p99, r.mil_med, r.mil_p99, r.mil_med / std::max(r.model_med, 1e-9), r.measured);
    else
      std::printf("%4dx%-4d model median %.3f ms p99 %.3f ms | TrackerMIL median %.3f ms p99 %.3f ms | MIL/model %.1fx\n",
                  r.w, r.h, r.model_med, r.model_p99, r.mil_med, r.mil_p99, r.mil_med / std::max(r.model_med, 1e-9));
  }
  const bool met = a.model_med <= 2.0;
  if (json)
    std::printf("{\"bench\":\"target\",\"stage\":\"totals\",\"model_640x360_median_ms\":%.4f,\"target_ms\":2.0,\"target_met\":%s}\n",
                a.model_med, met ? "true" : "false");
  else
    std::printf("model at 640x360: median %.3f ms (target <= 2 ms: %s); thread CPU time\n", a.model_med, met ? "met" : "NOT met");
  return 0;
}

}  // namespace

KESTREL_BENCH(target, "designated target's appearance model vs cv::TrackerMIL, 640x360 and 1280x720", bench_target);

}  // namespace kestrel::bench
