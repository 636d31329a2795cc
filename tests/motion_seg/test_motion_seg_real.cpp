// Real footage (issue 9): UAV123@10fps car14, a drone FOLLOWING a car. OpenCV's
// goodFeaturesToTrack + pyramidal LK (forward-backward checked) give the correspondences (the
// project's own KLT lives in algo/features; OpenCV's is used here so that this test depends on
// nothing but the classifier). Intrinsics are unknown: a 60 deg horizontal field of view is
// assumed (the result is stable for 45-75 deg, see the report). A frame "finds the car" when at
// least 2 features labelled kMoving lie in the ground-truth box (+3 px). No height or attitude:
// the classifier runs on H + E alone. Skipped with a warning if the clip is not present
// (it lives in shared/, beside the repository).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "algo/motion_seg/motion_seg.h"

using namespace kestrel::algo;

namespace {

const char* kDir = KESTREL_SHARED_DIR "/data/real/uav123_car14/";  // tests/CMakeLists.txt

struct Result {
  int frames = 0, found_paper = 0, found_ours = 0, found_prior = 0;
  long out_paper = 0, out_ours = 0, out_prior = 0;
};

bool run_clip(int max_frames, Result& r) {
  std::ifstream f(std::string(kDir) + "car14_640x360_420_10fps_120f.y4m", std::ios::binary);
  std::ifstream g(std::string(kDir) + "gt_y4m_640x360.csv");
  if (!f || !g) return false;
  constexpr int W = 640, Hh = 360;
  std::string line;
  std::getline(f, line);  // stream header
  std::vector<cv::Rect2d> gt;
  std::getline(g, line);
  while (std::getline(g, line)) {
    double i, s, x, y, w, h;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &i, &s, &x, &y, &w, &h) == 6) gt.emplace_back(x, y, w, h);
  }
  const double fpx = (W / 2.0) / std::tan(30.0 * M_PI / 180.0);
  cv::Mat prev_img, img(Hh, W, CV_8U);
  static HomographyResult H;
  static EssentialResult E;
  for (int k = 0; k < max_frames && std::getline(f, line); ++k) {
    f.read(reinterpret_cast<char*>(img.data), W * Hh);
    f.ignore(W * Hh / 2);
    if (!f) break;
    if (k > 0 && k < static_cast<int>(gt.size()) && !std::isnan(gt[k].x)) {
      std::vector<cv::Point2f> p0, p1, pb;
      std::vector<uchar> st, stb;
      std::vector<float> err;
      cv::goodFeaturesToTrack(prev_img, p0, 800, 0.01, 7);
      cv::calcOpticalFlowPyrLK(prev_img, img, p0, p1, st, err, cv::Size(21, 21), 3);
      cv::calcOpticalFlowPyrLK(img, prev_img, p1, pb, stb, err, cv::Size(21, 21), 3);
      std::vector<Eigen::Vector2d> a, b;
      std::vector<cv::Point2f> pix;
      for (std::size_t i = 0; i < p0.size(); ++i)
        if (st[i] && stb[i] && cv::norm(pb[i] - p0[i]) < 0.5) {
          a.emplace_back((p0[i].x - W / 2.0) / fpx, (p0[i].y - Hh / 2.0) / fpx);
          b.emplace_back((p1[i].x - W / 2.0) / fpx, (p1[i].y - Hh / 2.0) / fpx);
          pix.push_back(p1[i]);
        }
      RansacParams hp;
      hp.threshold = 1.5 / fpx;
      hp.seed = static_cast<std::uint64_t>(k);
      RansacParams ep = hp;
      ep.threshold = 1.0 / fpx;
      if (estimate_homography(a, b, hp, H) == GeometryStatus::kOk) {
        estimate_essential(a, b, ep, E);
        MotionSegParams mp;
        mp.eta1 = 1.5 / fpx;
        mp.eta2 = 1.0 / fpx;
        mp.noise_sigma = 0.3 / fpx;
        std::vector<MotionLabel> l(a.size());
        const cv::Rect2d box(gt[k].x - 3, gt[k].y - 3, gt[k].width + 6, gt[k].height + 6);
        ++r.frames;
        // m = 0: the paper's rule; 1: plane+parallax on H + E alone; 2: plane+parallax with a
        // coarse "down" prior (a camera pitched 45 deg down on a level vehicle), which picks
        // between E's plane solution and its homography twin.
        for (int m = 0; m < 3; ++m) {
          mp.mode = m == 0 ? MotionSegMode::kPaperTwoTest : MotionSegMode::kPlaneParallax;
          MotionContext ctx;
          if (m == 2) {
            ctx.ground_normal_cam = Eigen::Vector3d(0, 1, 1).normalized();
            ctx.normal_valid = true;
            ctx.normal_coarse = true;
          }
          classify_motion(a, b, H, &E, mp, ctx, l);
          int in = 0, out = 0;
          for (std::size_t i = 0; i < l.size(); ++i)
            if (l[i] == MotionLabel::kMoving) (box.contains(cv::Point2d(pix[i].x, pix[i].y)) ? in : out)++;
          (m == 0 ? r.found_paper : m == 1 ? r.found_ours : r.found_prior) += in >= 2;
          (m == 0 ? r.out_paper : m == 1 ? r.out_ours : r.out_prior) += out;
        }
      }
    }
    img.copyTo(prev_img);
  }
  return true;
}

void check(int max_frames) {
  Result r;
  if (!run_clip(max_frames, r)) {
    WARN("uav123_car14 clip not found under " << kDir << ": skipped");
    return;
  }
  std::printf("uav123_car14 (%d frame pairs): car found by the paper rule in %.1f %% of frames (%.2f moving "
              "features/frame outside the box), by plane+parallax on H+E alone in %.1f %% (%.2f outside), "
              "with a coarse down prior in %.1f %% (%.2f outside)\n",
              r.frames, 100.0 * r.found_paper / r.frames, double(r.out_paper) / r.frames,
              100.0 * r.found_ours / r.frames, double(r.out_ours) / r.frames, 100.0 * r.found_prior / r.frames,
              double(r.out_prior) / r.frames);
  REQUIRE(r.frames >= max_frames - 2);
  // H + E alone: E picks the wrong homography twin in some frames (measured 83 % over 119 pairs).
  REQUIRE(r.found_ours >= 0.7 * r.frames);
  // Issue 9: the followed car yields moving features in >= 90 % of the frames (measured 100 %).
  REQUIRE(r.found_prior >= 0.9 * r.frames);
  REQUIRE(r.out_prior <= 3 * r.frames);
  REQUIRE(r.found_paper <= 0.2 * r.frames);
  REQUIRE(r.out_ours <= 3 * r.frames);  // few false moving features per frame
}

}  // namespace

TEST_CASE("real footage: plane+parallax keeps the followed car, the paper rule loses it", "[motion_seg][real]") {
  check(40);
}

TEST_CASE("real footage: full 120-frame clip", "[.long][motion_seg][real]") { check(120); }
