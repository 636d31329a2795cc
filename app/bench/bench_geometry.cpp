// kestrel-bench geometry: the front end's geometry stage (homography + essential matrix) on
// 500 correspondences with 30 % gross outliers (synthetic: camera 45 deg down at 10-40 m,
// ground + static structure up to 15 m, 0.5 px noise at f = 500), against calib3d's
// findHomography(RANSAC) + findEssentialMat(RANSAC) on the same data in the same run.
// Also times classify_motion (plane + parallax) on the same correspondences.
//   --json        one JSON object per stage line, then a totals line
//   --seed N      scene seed base (default 1)
//   --reps N      scenes / repetitions (default 200)
// Accuracy: homography = RMS transfer error of the noise-free ground points (px);
// essential = rotation error (deg) of the decomposed pose (calib3d: recoverPose on its mask).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "algo/geometry/essential.h"
#include "algo/geometry/homography.h"
#include "algo/motion_seg/motion_seg.h"
#include "app/bench/bench.h"
#include "tests/geometry/scene.h"

#ifdef KESTREL_HAVE_CALIB3D
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#endif

namespace kestrel::bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kF = 500.0;


double us_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

double rms_ground_px(const Eigen::Matrix3d& H, const test::TwoViewScene& s) {
  double ss = 0;
  int n = 0;
  for (const auto& c : s.pts)
    if (c.cls == test::PointClass::kGround) {
      const double e = algo::homography_transfer_error(H, c.prev_true, c.cur_true);
      ss += e * e;
      ++n;
    }
  return std::sqrt(ss / std::max(n, 1)) * kF;
}

void line(bool json, const char* stage, const Series& t, const Series& acc, const char* acc_name) {
  if (json)
    std::printf("{\"bench\":\"geometry\",\"stage\":\"%s\",\"n\":%zu,\"median_us\":%.2f,\"p99_us\":%.2f,"
                "\"%s_median\":%.5f,\"%s_p99\":%.5f}\n",
                stage, t.v.size(), t.q(0.5), t.q(0.99), acc_name, acc.q(0.5), acc_name, acc.q(0.99));
  else
    std::printf("%-28s median %9.1f us  p99 %9.1f us   %s median %.4f p99 %.4f\n", stage, t.q(0.5), t.q(0.99),
                acc_name, acc.q(0.5), acc.q(0.99));
}

int run(int argc, char** argv) {
  bool json = false;
  int reps = 200;
  std::uint32_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = static_cast<std::uint32_t>(std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: kestrel-bench geometry [--json] [--seed N] [--reps N]\n");
      return 2;
    }
  }
  // Scenes first (not timed): 350 inliers (250 ground + 100 structure) + 150 gross outliers.
  std::vector<test::TwoViewScene> scenes;
  test::SceneParams sp;
  sp.n_ground = 250;
  sp.n_structure = 100;
  sp.n_outlier = 150;
  sp.max_rotation_deg = 2.0;
  for (int r = 0; r < reps; ++r) {
    sp.height_m = 10.0 + 10.0 * (r % 4);
    scenes.push_back(test::make_two_view(sp, seed + static_cast<std::uint32_t>(r)));
  }
  algo::RansacParams hp;
  hp.threshold = 2.0 / kF;
  algo::RansacParams ep;
  ep.threshold = 1.0 / kF;
  algo::MotionSegParams mp;
  mp.eta1 = 2.0 / kF;
  mp.eta2 = 1.5 / kF;
  mp.noise_sigma = 0.5 / kF;
  static algo::HomographyResult h;
  static algo::EssentialResult e;
  std::vector<algo::MotionLabel> labels(600);
  Series t_h, t_e, t_seg, t_tot, a_h, a_e, it_h, it_e;
  int fails = 0;
  for (int r = 0; r < reps; ++r) {
    const auto& s = scenes[static_cast<std::size_t>(r)];
    const auto prev = s.prev(), cur = s.cur();
    hp.seed = ep.seed = static_cast<std::uint64_t>(r) + 1;
    auto t0 = Clock::now();
    const auto sh = algo::estimate_homography(prev, cur, hp, h);
    const double dh = us_since(t0);
    t0 = Clock::now();
    const auto se = algo::estimate_essential(prev, cur, ep, e);
    const double de = us_since(t0);
    std::span<algo::MotionLabel> lab(labels.data(), prev.size());
    t0 = Clock::now();
    algo::classify_motion(prev, cur, h, &e, mp, algo::MotionContext{}, lab);
    t_seg.add(us_since(t0));
    if (sh != algo::GeometryStatus::kOk || se != algo::GeometryStatus::kOk) ++fails;
    t_h.add(dh);
    t_e.add(de);
    t_tot.add(dh + de);
    a_h.add(rms_ground_px(h.H, s));
    a_e.add(test::rotation_angle_deg(e.R, s.R));
    it_h.add(h.iterations);
    it_e.add(e.iterations);
  }
  if (!json) std::printf("kestrel-bench geometry: %d scenes, 500 correspondences, 30 %% outliers\n", reps);
  line(json, "kestrel_homography", t_h, a_h, "rms_px");
  line(json, "kestrel_essential", t_e, a_e, "rot_err_deg");
  line(json, "kestrel_classify_motion", t_seg, t_seg, "us");
  line(json, "kestrel_total", t_tot, a_e, "rot_err_deg");
  double ratio_med = 0, ratio_p99 = 0;
#ifdef KESTREL_HAVE_CALIB3D
  cv::setNumThreads(1);
  Series c_h, c_e, c_rp, c_tot, ca_h, ca_e;
  for (int r = 0; r < reps; ++r) {
    const auto& s = scenes[static_cast<std::size_t>(r)];
    std::vector<cv::Point2d> a, b;
    for (const auto& c : s.pts) {
      a.emplace_back(c.prev.x(), c.prev.y());
      b.emplace_back(c.cur.x(), c.cur.y());
    }
    cv::setRNGSeed(r + 1);
    auto t0 = Clock::now();
    cv::Mat Hcv = cv::findHomography(a, b, cv::RANSAC, 2.0 / kF, cv::noArray(), 2000, 0.999);
    const double dh = us_since(t0);
    cv::Mat mask;
    t0 = Clock::now();
    cv::Mat Ecv = cv::findEssentialMat(a, b, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, 1.0 / kF, mask);
    const double de = us_since(t0);
    cv::Mat Rcv, tcv;
    t0 = Clock::now();
    if (Ecv.rows >= 3) cv::recoverPose(Ecv.rowRange(0, 3), a, b, cv::Mat::eye(3, 3, CV_64F), Rcv, tcv, mask);
    const double drp = us_since(t0);
    c_h.add(dh);
    c_e.add(de);
    c_rp.add(de + drp);
    c_tot.add(dh + de + drp);
    Eigen::Matrix3d H = Eigen::Matrix3d::Identity(), R = Eigen::Matrix3d::Identity();
    if (!Hcv.empty())
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) H(i, j) = Hcv.at<double>(i, j);
    if (!Rcv.empty())
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R(i, j) = Rcv.at<double>(i, j);
    ca_h.add(rms_ground_px(H, s));
    ca_e.add(test::rotation_angle_deg(R, s.R));
  }
  line(json, "calib3d_findHomography", c_h, ca_h, "rms_px");
  line(json, "calib3d_findEssentialMat", c_e, ca_e, "rot_err_deg");
  line(json, "calib3d_findEssentialMat+recoverPose", c_rp, ca_e, "rot_err_deg");
  line(json, "calib3d_total", c_tot, ca_e, "rot_err_deg");
  ratio_med = c_tot.q(0.5) / t_tot.q(0.5);
  ratio_p99 = c_tot.q(0.99) / t_tot.q(0.99);
  if (json)
    std::printf("{\"bench\":\"geometry\",\"stage\":\"totals\",\"reps\":%d,\"failures\":%d,\"speedup_median\":%.2f,"
                "\"speedup_p99\":%.2f,\"h_iters_median\":%.0f,\"e_iters_median\":%.0f,"
                "\"h_rms_px_ours\":%.4f,\"h_rms_px_calib3d\":%.4f,\"rot_err_deg_ours\":%.4f,\"rot_err_deg_calib3d\":%.4f}\n",
                reps, fails, ratio_med, ratio_p99, it_h.q(0.5), it_e.q(0.5), a_h.q(0.5), ca_h.q(0.5), a_e.q(0.5),
                ca_e.q(0.5));
  else
    std::printf("speed-up vs calib3d (H + E + pose): median %.2fx, p99 %.2fx; failures %d; iterations H %.0f E %.0f\n",
                ratio_med, ratio_p99, fails, it_h.q(0.5), it_e.q(0.5));
#else
  if (json)
    std::printf("{\"bench\":\"geometry\",\"stage\":\"totals\",\"reps\":%d,\"failures\":%d,\"calib3d\":false}\n", reps,
                fails);
  else
    std::printf("(calib3d not available: no reference)\n");
  (void)ratio_med;
  (void)ratio_p99;
#endif
  return fails == 0 ? 0 : 1;
}

}  // namespace
}  // namespace kestrel::bench

KESTREL_BENCH(geometry, "homography + essential (+ motion classifier) vs calib3d on 500 matches, 30% outliers",
              kestrel::bench::run);
