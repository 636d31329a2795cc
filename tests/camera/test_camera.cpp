#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "algo/camera/camera_model.h"
#include "app/config/calibration.h"
#include "tests/support/alloc_guard.h"

#ifdef KESTREL_HAVE_CALIB3D
#include <opencv2/calib3d.hpp>
#endif

using namespace kestrel::algo;

namespace {
CameraIntrinsics wide_lens() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 420;
  k.fy = 418;
  k.cx = 322;
  k.cy = 236;
  k.dist = {-0.28, 0.09, 0.0012, -0.0008, -0.012};
  return k;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/kestrel_test_" + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST_CASE("distortion round trip is exact over the whole image") {
  CameraModel cam;
  REQUIRE(cam.init(wide_lens()) == CameraStatus::kOk);
  double worst = 0;
  for (int v = 0; v < 480; v += 16) {
    for (int u = 0; u < 640; u += 16) {
      Eigen::Vector2d n;
      REQUIRE(cam.unproject({u, v}, n) == CameraStatus::kOk);
      worst = std::max(worst, (cam.project(n) - Eigen::Vector2d(u, v)).norm());
    }
  }
  REQUIRE(worst < 1e-6);
}

TEST_CASE("a camera without distortion is the plain pinhole") {
  CameraModel cam;
  REQUIRE(cam.init(intrinsics_from_hfov(640, 480, 90.0)) == CameraStatus::kOk);
  REQUIRE_FALSE(cam.has_distortion());
  REQUIRE(cam.intrinsics().fx == Approx(320.0 / std::tan(M_PI / 4)));
  Eigen::Vector2d n;
  REQUIRE(cam.unproject({639.5, 239.5}, n) == CameraStatus::kOk);
  REQUIRE(n.x() == Approx(1.0).epsilon(1e-3));
}

TEST_CASE("invalid intrinsics and non-finite pixels are refused") {
  CameraModel cam;
  CameraIntrinsics k = wide_lens();
  k.fx = 0;
  REQUIRE(cam.init(k) == CameraStatus::kInvalid);
  k = wide_lens();
  k.dist[0] = NAN;
  REQUIRE(cam.init(k) == CameraStatus::kInvalid);
  REQUIRE(cam.init(wide_lens()) == CameraStatus::kOk);
  Eigen::Vector2d n;
  REQUIRE(cam.unproject({NAN, 3}, n) == CameraStatus::kInvalid);
}

TEST_CASE("undistortion reports non-convergence instead of a wrong point") {
  CameraIntrinsics k = wide_lens();
  k.dist = {-2.0, 0, 0, 0, 0};  // pathological lens: radial factor crosses zero
  CameraModel cam;
  REQUIRE(cam.init(k) == CameraStatus::kOk);
  Eigen::Vector2d n;
  const CameraStatus s = cam.undistort({2.0, 2.0}, n);
  if (s == CameraStatus::kOk) {
    REQUIRE((cam.distort(n) - Eigen::Vector2d(2.0, 2.0)).norm() < 1e-9);
  } else {
    REQUIRE(s == CameraStatus::kNotConverged);
  }
}

TEST_CASE("unproject does not allocate") {
  CameraModel cam;
  REQUIRE(cam.init(wide_lens()) == CameraStatus::kOk);
  Eigen::Vector2d n, acc = Eigen::Vector2d::Zero();
  REQUIRE_NO_ALLOC(for (int i = 0; i < 1000; ++i) {
    (void)cam.unproject({i % 640, i % 480}, n);
    acc += n;
  });
  REQUIRE(std::isfinite(acc.x()));
}

#ifdef KESTREL_HAVE_CALIB3D
TEST_CASE("matches OpenCV calib3d (reference oracle) for projection and undistortion") {
  const CameraIntrinsics k = wide_lens();
  CameraModel cam;
  REQUIRE(cam.init(k) == CameraStatus::kOk);
  cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 639), uy(0, 479);
  std::vector<cv::Point2d> px, und;
  for (int i = 0; i < 500; ++i) px.emplace_back(ux(rng), uy(rng));
  cv::undistortPoints(px, und, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  double worst_und = 0, worst_proj = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector2d n;
    REQUIRE(cam.unproject({px[i].x, px[i].y}, n) == CameraStatus::kOk);
    worst_und = std::max(worst_und, (n - Eigen::Vector2d(und[i].x, und[i].y)).norm() * k.fx);
    std::vector<cv::Point3d> obj{{n.x(), n.y(), 1.0}};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
    worst_proj = std::max(worst_proj, (cam.project(n) - Eigen::Vector2d(img[0].x, img[0].y)).norm());
  }
  REQUIRE(worst_und < 1e-3);   // pixels
  REQUIRE(worst_proj < 1e-9);  // pixels
}
#endif

TEST_CASE("loads an OpenCV calibration YAML") {
  const std::string path = write_temp("calib.yaml", R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 420., 0., 322., 0., 418., 236., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.28, 0.09, 0.0012, -0.0008, -0.012 ]
)");
  CameraIntrinsics k;
  std::string err;
  REQUIRE(kestrel::app::load_calibration(path, k, err));
  REQUIRE(k.width == 640);
  REQUIRE(k.fx == 420.0);
  REQUIRE(k.cy == 236.0);
  REQUIRE(k.dist[4] == -0.012);
  REQUIRE(kestrel::app::check_calibration_size(k, 640, 480, err));
  REQUIRE_FALSE(kestrel::app::check_calibration_size(k, 640, 360, err));
  REQUIRE(err.find("640x480") != std::string::npos);
}

TEST_CASE("calibration errors name the file and the key") {
  CameraIntrinsics k;
  std::string err;
  REQUIRE_FALSE(kestrel::app::load_calibration("/nonexistent/calib.yaml", k, err));
  REQUIRE(err.find("cannot open") != std::string::npos);

  const std::string no_k = write_temp("nok.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n");
  REQUIRE_FALSE(kestrel::app::load_calibration(no_k, k, err));
  REQUIRE(err.find("camera_matrix") != std::string::npos);

  const std::string garbage = write_temp("garbage.yaml", "%YAML:1.0\n---\n: : [ unclosed\n");
  REQUIRE_FALSE(kestrel::app::load_calibration(garbage, k, err));
  REQUIRE(err.find("garbage.yaml") != std::string::npos);

  const std::string rational = write_temp("rational.yaml", R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 420., 0., 322., 0., 418., 236., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 8
   dt: d
   data: [ -0.28, 0.09, 0.0012, -0.0008, -0.012, 0.5, 0, 0 ]
)");
  REQUIRE_FALSE(kestrel::app::load_calibration(rational, k, err));
  REQUIRE(err.find("term 5") != std::string::npos);
}

TEST_CASE("calibration: a negative focal length and absurd distortion are refused with their own message") {
  CameraIntrinsics k;
  std::string err;
  auto calib = [](const std::string& name, const std::string& kdata, const std::string& ddata) {
    return write_temp(name, "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                            "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " + kdata +
                            " ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                            "   data: [ " + ddata + " ]\n");
  };
  const std::string K = "420., 0., 322., 0., 418., 236., 0., 0., 1.";
  REQUIRE_FALSE(kestrel::app::load_calibration(calib("negfx.yaml", "-420., 0., 322., 0., 418., 236., 0., 0., 1.", "0, 0, 0, 0, 0"), k, err));
  REQUIRE(err.find("fx, fy must be positive") != std::string::npos);
  REQUIRE(err.find("skew") == std::string::npos);
  for (const char* d : {"1e30, 0, 0, 0, 0", "-1e30, 0, 0, 0, 0", "0, 0, 0, 0, 1e30", "-2.0, 0, 0, 0, 0", "0, 0, 5, 0, 0"}) {
    INFO(d);
    REQUIRE_FALSE(kestrel::app::load_calibration(calib("absurd.yaml", K, d), k, err));
    REQUIRE(err.find("distortion_coefficients:") != std::string::npos);
  }
  // Real lenses pass: barrel (the loader test's), mild pincushion, none.
  for (const char* d : {"-0.28, 0.09, 0.0012, -0.0008, -0.012", "0.05, 0.01, 0, 0, 0", "0, 0, 0, 0, 0"}) {
    INFO(d);
    REQUIRE(kestrel::app::load_calibration(calib("real.yaml", K, d), k, err));
  }
}
