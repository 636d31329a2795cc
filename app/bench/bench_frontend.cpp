// kestrel-bench frontend: the whole visual front end (algo/frontend) per stage, against the
// paper's reference pipeline built from OpenCV on the SAME pre-rendered frames in the same run:
//   goodFeaturesToTrack every frame (N corners, quality 0.01, min distance 8) on frame k-1 +
//   calcOpticalFlowPyrLK (21x21, maxLevel 3) + findHomography(RANSAC, 1.5 px) +
//   findEssentialMat(RANSAC, 0.999, 1 px) + the paper's two-test rule (eta1 = 2 px transfer,
//   eta2 = 1 px Sampson),
// and against the same OpenCV pipeline like for like ("ref-lfl"): Kestrel's LK window and
// pyramid depth, and Kestrel's detection policy (features are tracked on from frame to frame;
// goodFeaturesToTrack runs only in the grid cells holding fewer than their share, for what they
// miss, away from the features already held).
// Timing: thread CPU time (CLOCK_THREAD_CPUTIME_ID), and the three pipelines run interleaved
// frame by frame, so that a shared machine's load changes hit all of them alike.
// Frames: tests/frontend/synthetic_scene.h (camera over textured ground, two moving textured
// targets; exact homographies), so the moving-feature F1 of both pipelines is computed against
// the truth: a correspondence is truly moving when it lies inside a target footprint in both
// frames (1 px inside), truly static when outside every footprint in both (3 px outside);
// the rest is not scored.
//   --features N   tracked features (default 500)      --size WxH  (default 640x480)
//   --frames N     frames (default 60)                  --seed N    scene seed (default 7)
//   --json         one JSON object per stage, then one with totals and ratios
//   --cv-threads N OpenCV threads for the reference (default 1: both pipelines single-core)
//   --no-reference Kestrel only (e.g. under callgrind)
//   --only P       run one pipeline: kestrel, paper, lfl, or none (frames rendered, nothing run);
//                  an instruction count of P minus that of none is P's own (tools/insn_count.sh)
//   --sweep        features 200/500/1000/2000 at 640x480 and 1280x720 (one summary line each)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "algo/camera/camera_model.h"
#include "algo/frontend/frontend.h"
#include "app/bench/bench.h"
#include "rtos_shim/clock/clock.h"
#include "tests/frontend/synthetic_scene.h"

// Region markers for app/bench/insn_count.py (qemu-user's block log names the main binary's
// symbols): each is called before the code of its region, so a guest instruction count can be
// split by pipeline in one run. They do nothing.
extern "C" {
[[gnu::noinline]] void kestrel_insn_region_kestrel() { asm volatile(""); }
[[gnu::noinline]] void kestrel_insn_region_paper() { asm volatile(""); }
[[gnu::noinline]] void kestrel_insn_region_lfl() { asm volatile(""); }
[[gnu::noinline]] void kestrel_insn_region_other() { asm volatile(""); }
}

#ifdef KESTREL_HAVE_CALIB3D
#include <opencv2/calib3d.hpp>
#endif

namespace kestrel::bench {
namespace {

// Thread CPU time: what this thread spent, not what the machine's other load took from it.
std::int64_t now_ns() {
  static const rt::ThreadCpuClock cpu;
  return cpu.now_ns();
}


struct F1 {
  long tp = 0, fp = 0, fn = 0, tn = 0;
  double f1() const { return tp ? 2.0 * tp / (2.0 * tp + fp + fn) : 0.0; }
  void add(int truth, bool moving) {  // truth: 1 moving, 0 static, -1 unscored
    if (truth < 0) return;
    if (truth == 1) (moving ? tp : fn)++;
    else (moving ? fp : tn)++;
  }
};

int truth_of(const test::SyntheticScene& s, int k, const Eigen::Vector2d& prev, const Eigen::Vector2d& cur) {
  const int a = s.target_at(k - 1, prev, 1.0), b = s.target_at(k, cur, 1.0);
  if (a >= 0 && a == b) return 1;
  if (s.target_at(k - 1, prev, -3.0) < 0 && s.target_at(k, cur, -3.0) < 0) return 0;
  return -1;
}

struct Config {
  int w = 640, h = 480, features = 500, frames = 60;
  std::uint32_t seed = 7;
  bool json = false, reference = true;
  int cv_threads = 1;
  unsigned pipelines = 7;  // bit 0 Kestrel, bit 1 the paper's pipeline, bit 2 like for like
};

// One OpenCV pipeline's per-stage times and scores.
struct RefResult {
  Series gftt, lk, h, e, cls, total;
  F1 f1;
  int ok = 0;
  double feats = 0;
};

struct Result {
  Series k_track, k_undist, k_h, k_e, k_cls, k_meas, k_total;
  F1 kf1;
  int k_ok = 0, scored = 0;
  double k_feats = 0;
  RefResult paper, lfl;  // the paper's pipeline; like for like
};

void stage_line(const Config& c, const char* pipe, const char* stage, const Series& s) {
  if (c.json)
    std::printf("{\"bench\":\"frontend\",\"pipeline\":\"%s\",\"stage\":\"%s\",\"size\":\"%dx%d\",\"features\":%d,"
                "\"n\":%zu,\"median_ms\":%.4f,\"p99_ms\":%.4f}\n",
                pipe, stage, c.w, c.h, c.features, s.v.size(), s.q(0.5), s.q(0.99));
  else
    std::printf("  %-9s %-11s median %8.3f ms   p99 %8.3f ms\n", pipe, stage, s.q(0.5), s.q(0.99));
}

int run_config(const Config& c, Result& r) {
  test::SceneParams sp;
  sp.width = c.w;
  sp.height = c.h;
  sp.seed = c.seed;
  sp.target_w = c.w * 46 / 640;
  sp.target_h = c.w * 26 / 640;
  sp.cam_speed_px = 6.0 * c.w / 640.0;
  sp.target_speed = std::max(2, static_cast<int>(std::lround(4.0 * c.w / 640.0)));
  test::SyntheticScene scene(sp);
  std::vector<cv::Mat> frames(static_cast<std::size_t>(c.frames));
  for (int k = 0; k < c.frames; ++k) scene.render(k, frames[static_cast<std::size_t>(k)]);
  const double f = scene.focal();
  algo::CameraIntrinsics ki;
  ki.width = c.w;
  ki.height = c.h;
  ki.fx = ki.fy = f;
  ki.cx = scene.K()(0, 2);
  ki.cy = scene.K()(1, 2);
  algo::CameraModel cam;
  if (cam.init(ki) != algo::CameraStatus::kOk) return 2;

  // --- Kestrel -------------------------------------------------------------------------
  algo::FrontendParams fp;
  fp.features.target_features = c.features;
  fp.now_ns = &now_ns;
  auto fe = std::make_unique<algo::Frontend>();
  if (fe->init(fp, cam) != algo::FrontendStatus::kOk) {
    std::fprintf(stderr, "frontend init failed\n");
    return 2;
  }
  algo::FrameMotion m;
  algo::MeasurementScan scan;
  auto kestrel_frame = [&](int k) {
    const std::int64_t t0 = now_ns();
    const algo::FrontendStatus st = fe->process(frames[static_cast<std::size_t>(k)], 1'000'000'000LL + k * 33'333'333LL,
                                                algo::FrontendContext{}, m, scan);
    const double total_ms = static_cast<double>(now_ns() - t0) * 1e-6;
    if (k < 2) return;  // warm-up (first frame detects everything)
    const algo::FrontendTimings& t = fe->timings();
    r.k_track.add(t.track_ns * 1e-6);
    r.k_undist.add(t.undistort_ns * 1e-6);
    r.k_h.add(t.homography_ns * 1e-6);
    r.k_e.add(t.essential_ns * 1e-6);
    r.k_cls.add(t.classify_ns * 1e-6);
    r.k_meas.add(t.measure_ns * 1e-6);
    r.k_total.add(total_ms);
    r.k_feats += static_cast<double>(fe->correspondences());
    if (st != algo::FrontendStatus::kOk) return;
    ++r.k_ok;
    for (std::size_t i = 0; i < fe->correspondences(); ++i) {
      const algo::TrackedFeature& tf = fe->tracker()[fe->correspondence_index(i)];
      r.kf1.add(truth_of(scene, k, tf.prev_px.cast<double>(), tf.cur_px.cast<double>()), fe->label(i) == algo::MotionLabel::kMoving);
    }
  };

  // --- Reference (OpenCV): the paper's pipeline, and like for like ----------------------
#ifdef KESTREL_HAVE_CALIB3D
  cv::setNumThreads(c.cv_threads);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << f, 0, ki.cx, 0, f, ki.cy, 0, 0, 1);
  const algo::FeatureTrackerParams& tp = fe->tracker().params();
  struct RefState {
    cv::Size win;
    int max_level;
    bool every_frame;             // true: the paper (detect N every frame); false: Kestrel's policy
    std::vector<cv::Point2f> held;  // like for like: the features tracked into the last frame
  };
  RefState paper{cv::Size(21, 21), 3, true, {}};
  RefState lfl{cv::Size(tp.lk_window, tp.lk_window), tp.pyramid_levels - 1, false, {}};
  std::vector<cv::Point2f> p0, p1, extra;
  std::vector<unsigned char> status;
  std::vector<float> err;
  std::vector<cv::Point2f> a, b;
  cv::Mat mask;
  auto reference_frame = [&](int k, RefState& st, RefResult& rr) {
    const cv::Mat& prev = frames[static_cast<std::size_t>(k - 1)];
    const cv::Mat& cur = frames[static_cast<std::size_t>(k)];
    const auto t0 = now_ns();
    if (st.every_frame) {
      cv::goodFeaturesToTrack(prev, p0, c.features, 0.01, 8.0);
    } else {
      // Kestrel's policy: features are tracked on; only grid cells holding fewer than their share
      // (N / cells) are searched, for what they miss, away from the features held (8 px).
      p0 = st.held;
      const int gc = tp.grid_cols, gr = tp.grid_rows;
      const int cw = (prev.cols + gc - 1) / gc, ch = (prev.rows + gr - 1) / gr;
      const int cap = (c.features + gc * gr - 1) / (gc * gr);
      std::vector<int> count(static_cast<std::size_t>(gc * gr), 0);
      for (const auto& q : p0)
        ++count[static_cast<std::size_t>(std::min(gr - 1, static_cast<int>(q.y) / ch) * gc +
                                         std::min(gc - 1, static_cast<int>(q.x) / cw))];
      bool masked = false;
      for (int cell = 0; cell < gc * gr; ++cell) {
        const int need = std::min(cap - count[static_cast<std::size_t>(cell)], c.features - static_cast<int>(p0.size()));
        if (need <= 0) continue;
        if (!masked) {
          mask.create(prev.size(), CV_8UC1);
          mask.setTo(255);
          for (const auto& q : st.held) cv::circle(mask, q, 8, cv::Scalar(0), -1);
          masked = true;
        }
        const cv::Rect roi = cv::Rect((cell % gc) * cw, (cell / gc) * ch, cw, ch) & cv::Rect(0, 0, prev.cols, prev.rows);
        cv::goodFeaturesToTrack(prev(roi), extra, need, 0.01, 8.0, mask(roi));
        for (const auto& q : extra) p0.emplace_back(q.x + static_cast<float>(roi.x), q.y + static_cast<float>(roi.y));
      }
    }
    const auto t1 = now_ns();
    if (!p0.empty()) cv::calcOpticalFlowPyrLK(prev, cur, p0, p1, status, err, st.win, st.max_level);
    a.clear();
    b.clear();
    for (std::size_t i = 0; i < p0.size(); ++i)
      if (status[i] && p1[i].x >= 0 && p1[i].y >= 0 && p1[i].x < cur.cols && p1[i].y < cur.rows) {
        a.push_back(p0[i]);
        b.push_back(p1[i]);
      }
    if (!st.every_frame) st.held = b;
    const auto t2 = now_ns();
    cv::Mat hmask, emask, H, E;
    if (a.size() >= 8) H = cv::findHomography(a, b, cv::RANSAC, 1.5, hmask);
    const auto t3 = now_ns();
    if (a.size() >= 8) E = cv::findEssentialMat(a, b, K, cv::RANSAC, 0.999, 1.0, emask);
    const auto t4 = now_ns();
    // The paper's rule: homography outliers (eta1) that are off their epipolar line (eta2).
    std::vector<unsigned char> moving(a.size(), 0);
    const bool okH = H.rows == 3 && H.cols == 3, okE = E.rows == 3 && E.cols == 3;
    if (okH) {
      const cv::Matx33d Hm(H);
      cv::Matx33d F = cv::Matx33d::eye();
      if (okE) {
        const cv::Matx33d Km(K), Em(E.rowRange(0, 3));
        F = Km.inv().t() * Em * Km.inv();
      }
      for (std::size_t i = 0; i < a.size(); ++i) {
        const cv::Vec3d pa(a[i].x, a[i].y, 1.0);
        const cv::Vec3d q = Hm * pa;
        const double ex = q[0] / q[2] - b[i].x, ey = q[1] / q[2] - b[i].y;
        if (std::hypot(ex, ey) <= 2.0) continue;
        if (!okE) {
          moving[i] = 1;
          continue;
        }
        const cv::Vec3d pb(b[i].x, b[i].y, 1.0);
        const cv::Vec3d Fx = F * pa, Ftx = F.t() * pb;
        const double num = pb.dot(Fx);
        const double den = Fx[0] * Fx[0] + Fx[1] * Fx[1] + Ftx[0] * Ftx[0] + Ftx[1] * Ftx[1];
        const double sampson = den > 0 ? std::abs(num) / std::sqrt(den) : 0.0;
        moving[i] = sampson > 1.0;
      }
    }
    const auto t5 = now_ns();
    if (k < 2) return;
    rr.gftt.add((t1 - t0) * 1e-6);
    rr.lk.add((t2 - t1) * 1e-6);
    rr.h.add((t3 - t2) * 1e-6);
    rr.e.add((t4 - t3) * 1e-6);
    rr.cls.add((t5 - t4) * 1e-6);
    rr.total.add((t5 - t0) * 1e-6);
    rr.feats += static_cast<double>(a.size());
    if (!okH || !okE) return;
    ++rr.ok;
    for (std::size_t i = 0; i < a.size(); ++i)
      rr.f1.add(truth_of(scene, k, Eigen::Vector2d(a[i].x, a[i].y), Eigen::Vector2d(b[i].x, b[i].y)), moving[i] != 0);
  };
#endif

  // Interleaved, frame by frame: Kestrel on frame k, then each reference on (k-1, k).
  for (int k = 0; k < c.frames; ++k) {
    kestrel_insn_region_kestrel();
    if (c.pipelines & 1u) kestrel_frame(k);
#ifdef KESTREL_HAVE_CALIB3D
    if (c.reference && k >= 1) {
      kestrel_insn_region_paper();
      if (c.pipelines & 2u) reference_frame(k, paper, r.paper);
      kestrel_insn_region_lfl();
      if (c.pipelines & 4u) reference_frame(k, lfl, r.lfl);
    }
#endif
    kestrel_insn_region_other();
  }
  return 0;
}

void ref_lines(const Config& c, const char* name, const RefResult& rr) {
  stage_line(c, name, "gftt", rr.gftt);
  stage_line(c, name, "lk", rr.lk);
  stage_line(c, name, "homography", rr.h);
  stage_line(c, name, "essential", rr.e);
  stage_line(c, name, "classify", rr.cls);
  stage_line(c, name, "total", rr.total);
}

void report(const Config& c, const Result& r, bool per_stage) {
  const double n = std::max<std::size_t>(1, r.k_total.v.size());
  if (per_stage) {
    if (!c.json)
      std::printf("frontend %dx%d, %d features, %d frames (thread CPU time, median / p99 per frame; pipelines interleaved)\n",
                  c.w, c.h, c.features, c.frames);
    stage_line(c, "kestrel", "track", r.k_track);
    stage_line(c, "kestrel", "undistort", r.k_undist);
    stage_line(c, "kestrel", "homography", r.k_h);
    stage_line(c, "kestrel", "essential", r.k_e);
    stage_line(c, "kestrel", "classify", r.k_cls);
    stage_line(c, "kestrel", "measure", r.k_meas);
    stage_line(c, "kestrel", "total", r.k_total);
    if (!r.paper.total.v.empty()) ref_lines(c, "reference", r.paper);
    if (!r.lfl.total.v.empty()) ref_lines(c, "ref-lfl", r.lfl);
  }
  const double kt = r.k_total.q(0.5), rt = r.paper.total.q(0.5), lt = r.lfl.total.q(0.5);
  const double speedup = kt > 0 && rt > 0 ? rt / kt : 0.0;
  const double speedup_lfl = kt > 0 && lt > 0 ? lt / kt : 0.0;
  const double tracking_speedup = r.k_track.q(0.5) > 0 ? (r.paper.gftt.q(0.5) + r.paper.lk.q(0.5)) / r.k_track.q(0.5) : 0.0;
  const double tracking_speedup_lfl = r.k_track.q(0.5) > 0 ? (r.lfl.gftt.q(0.5) + r.lfl.lk.q(0.5)) / r.k_track.q(0.5) : 0.0;
  const double nl = std::max<std::size_t>(1, r.lfl.total.v.size()), np = std::max<std::size_t>(1, r.paper.total.v.size());
  if (c.json)
    std::printf("{\"bench\":\"frontend\",\"summary\":true,\"clock\":\"thread_cpu\",\"size\":\"%dx%d\",\"features\":%d,\"frames\":%d,"
                "\"kestrel_total_median_ms\":%.4f,\"kestrel_total_p99_ms\":%.4f,\"reference_total_median_ms\":%.4f,"
                "\"reference_total_p99_ms\":%.4f,\"speedup_total\":%.2f,\"speedup_tracking\":%.2f,"
                "\"reference_lfl_total_median_ms\":%.4f,\"reference_lfl_total_p99_ms\":%.4f,\"speedup_total_lfl\":%.2f,"
                "\"speedup_tracking_lfl\":%.2f,"
                "\"kestrel_correspondences\":%.1f,\"reference_correspondences\":%.1f,\"reference_lfl_correspondences\":%.1f,"
                "\"kestrel_ok\":%d,\"reference_ok\":%d,\"reference_lfl_ok\":%d,"
                "\"f1_kestrel\":%.4f,\"f1_reference\":%.4f,\"f1_reference_lfl\":%.4f,\"kestrel_tp\":%ld,\"kestrel_fp\":%ld,\"kestrel_fn\":%ld,"
                "\"reference_tp\":%ld,\"reference_fp\":%ld,\"reference_fn\":%ld}\n",
                c.w, c.h, c.features, c.frames, kt, r.k_total.q(0.99), rt, r.paper.total.q(0.99), speedup, tracking_speedup, lt,
                r.lfl.total.q(0.99), speedup_lfl, tracking_speedup_lfl, r.k_feats / n, r.paper.feats / np, r.lfl.feats / nl,
                r.k_ok, r.paper.ok, r.lfl.ok, r.kf1.f1(), r.paper.f1.f1(), r.lfl.f1.f1(), r.kf1.tp, r.kf1.fp, r.kf1.fn,
                r.paper.f1.tp, r.paper.f1.fp, r.paper.f1.fn);
  else
    std::printf("%dx%d %4d features: kestrel %7.3f ms (p99 %7.3f, %5.0f corr, F1 %.3f)  reference %7.3f ms (p99 %7.3f, "
                "%5.0f corr, F1 %.3f) speedup %.2fx (tracking %.2fx)  like-for-like %7.3f ms (%5.0f corr, F1 %.3f) "
                "speedup %.2fx (tracking %.2fx)\n",
                c.w, c.h, c.features, kt, r.k_total.q(0.99), r.k_feats / n, r.kf1.f1(), rt, r.paper.total.q(0.99),
                r.paper.feats / np, r.paper.f1.f1(), speedup, tracking_speedup, lt, r.lfl.feats / nl, r.lfl.f1.f1(),
                speedup_lfl, tracking_speedup_lfl);
}

int run(int argc, char** argv) {
  Config c;
  bool sweep = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) c.json = true;
    else if (!std::strcmp(argv[i], "--features") && i + 1 < argc) c.features = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) c.frames = std::max(4, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) c.seed = static_cast<std::uint32_t>(std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--cv-threads") && i + 1 < argc) c.cv_threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-reference")) c.reference = false;
    else if (!std::strcmp(argv[i], "--sweep")) sweep = true;
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) {
      const char* p = argv[++i];
      c.pipelines = !std::strcmp(p, "kestrel") ? 1u : !std::strcmp(p, "paper") ? 2u : !std::strcmp(p, "lfl") ? 4u
                    : !std::strcmp(p, "none") ? 0u : 8u;
      if (c.pipelines == 8u) {
        std::fprintf(stderr, "--only kestrel|paper|lfl|none\n");
        return 2;
      }
    }
    else if (!std::strcmp(argv[i], "--size") && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &c.w, &c.h) != 2 || c.w < 64 || c.h < 64) {
        std::fprintf(stderr, "--size WxH\n");
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: kestrel-bench frontend [--features N] [--size WxH] [--frames N] [--seed N] [--json] "
                   "[--cv-threads N] [--no-reference] [--only kestrel|paper|lfl|none] [--sweep]\n");
      return 2;
    }
  }
  if (c.features < 16 || c.features > static_cast<int>(algo::kMaxFeatures)) {
    std::fprintf(stderr, "--features must be in [16, %zu]\n", algo::kMaxFeatures);
    return 2;
  }
#ifndef KESTREL_HAVE_CALIB3D
  if (c.reference && !c.json) std::printf("(built without calib3d: no reference pipeline)\n");
#endif
  if (!sweep) {
    Result r;
    if (int rc = run_config(c, r)) return rc;
    report(c, r, true);
    return 0;
  }
  for (const auto& sz : {std::pair<int, int>{640, 480}, std::pair<int, int>{1280, 720}})
    for (int n : {200, 500, 1000, 2000}) {
      Config cc = c;
      cc.w = sz.first;
      cc.h = sz.second;
      cc.features = n;
      Result r;
      if (int rc = run_config(cc, r)) return rc;
      report(cc, r, false);
    }
  return 0;
}

}  // namespace

KESTREL_BENCH(frontend, "visual front end per stage vs the paper's OpenCV pipeline (gftt+LK+findHomography+findEssentialMat)", run);

}  // namespace kestrel::bench
