// Seeded synthetic two-view / multi-view scenes for the geometry and motion-segmentation tests
// and the geometry benchmark. World: x east, y north, z up, ground plane z = 0. The camera
// looks along its heading, pitched down (45 deg by default), at height h; x right, y down,
// z optical axis. Correspondences are returned in NORMALIZED image coordinates with pixel
// noise sigma_px / f added in both images, with their true class:
//   ground points, static off-plane structure (poles / boxes up to max_structure_m),
//   moving targets (car-sized boxes, 0-1.5 m high, on the ground, world velocity), gross outliers.
// Pose convention: X_cur = R X_prev + t; H = R + t n^T / d (n: down in the previous camera
// frame, d: previous height), normalized to H(2,2) = 1.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::test {

enum class PointClass : std::uint8_t { kGround, kStructure, kMover, kOutlier };

struct CameraPose {
  Eigen::Matrix3d R_wc = Eigen::Matrix3d::Identity();  // camera -> world (columns: cam axes in world)
  Eigen::Vector3d C = Eigen::Vector3d::Zero();         // centre, world
  Eigen::Vector3d to_cam(const Eigen::Vector3d& Xw) const { return R_wc.transpose() * (Xw - C); }
};

inline CameraPose make_pose(double height_m, double heading_rad, double pitch_down_rad, double roll_rad = 0,
                            const Eigen::Vector3d& xy = Eigen::Vector3d::Zero()) {
  // Heading 0 looks north (+y). Build x right, y down, z forward.
  const Eigen::Vector3d fwd(std::sin(heading_rad), std::cos(heading_rad), 0.0);
  const Eigen::Vector3d right(std::cos(heading_rad), -std::sin(heading_rad), 0.0);
  const Eigen::Vector3d z = std::cos(pitch_down_rad) * fwd - std::sin(pitch_down_rad) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x = right;
  const Eigen::Vector3d y = z.cross(x);
  CameraPose p;
  p.R_wc.col(0) = x;
  p.R_wc.col(1) = y;
  p.R_wc.col(2) = z;
  if (roll_rad != 0) p.R_wc = p.R_wc * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.C = Eigen::Vector3d(xy.x(), xy.y(), height_m);
  return p;
}

struct SceneParams {
  double f_px = 500, width_px = 640, height_px = 480;
  double sigma_px = 0.5;
  double height_m = 20;
  double pitch_down_deg = 45;
  Eigen::Vector3d cam_velocity_mps{0, 10, 0};  // world
  double dt_s = 0.1;
  double max_rotation_deg = 1.0;  // random inter-frame rotation (generic motion)
  int n_ground = 350, n_structure = 0, n_mover = 0, n_outlier = 150;
  double max_structure_m = 15;
  double min_structure_m = 0.5;
  int n_targets = 1;                              // mover boxes sharing n_mover points
  Eigen::Vector3d target_velocity_mps{5, 0, 0};   // world, each target
  bool random_target_velocity = false;            // generic: random heading, |v| in [3, 12] m/s
};

struct Correspondence {
  Eigen::Vector2d prev, cur;          // noisy, normalized
  Eigen::Vector2d prev_true, cur_true;
  PointClass cls;
  double height_m = 0;                // true height above ground (structure / mover)
  int object = -1;                    // target index for movers
};

struct TwoViewScene {
  std::vector<Correspondence> pts;
  Eigen::Matrix3d R, H;               // X_cur = R X_prev + t, cur ~ H prev
  Eigen::Vector3d t, n;               // n: ground normal ("down") in prev camera frame
  double d = 0;                       // previous camera height
  CameraPose prev_pose, cur_pose;
  std::vector<Eigen::Vector2d> prev() const {
    std::vector<Eigen::Vector2d> v;
    for (const auto& p : pts) v.push_back(p.prev);
    return v;
  }
  std::vector<Eigen::Vector2d> cur() const {
    std::vector<Eigen::Vector2d> v;
    for (const auto& p : pts) v.push_back(p.cur);
    return v;
  }
};

inline Eigen::Matrix3d random_rotation(std::mt19937& rng, double max_deg) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  // Draws are sequenced one per statement (C++ leaves the order of a call's arguments open, and
  // GCC evaluates them right to left on x86-64 but left to right on aarch64); the last component
  // is drawn first, the order in which these seeded scenes were first generated.
  Eigen::Vector3d axis;
  axis.z() = g(rng);
  axis.y() = g(rng);
  axis.x() = g(rng);
  axis.normalize();
  const double angle = u(rng) * max_deg * M_PI / 180.0;
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// Generates a two-view scene. Points are drawn by casting rays through random pixels of the
// previous image; a point is kept only if it projects inside the current image in front of it.
inline TwoViewScene make_two_view(const SceneParams& sp, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> noise(0, sp.sigma_px / sp.f_px);
  TwoViewScene s;
  s.prev_pose = make_pose(sp.height_m, 0, sp.pitch_down_deg * M_PI / 180.0);
  s.cur_pose = s.prev_pose;
  s.cur_pose.C += sp.cam_velocity_mps * sp.dt_s;
  s.cur_pose.R_wc = s.prev_pose.R_wc * random_rotation(rng, sp.max_rotation_deg);
  s.R = s.cur_pose.R_wc.transpose() * s.prev_pose.R_wc;
  s.t = s.cur_pose.R_wc.transpose() * (s.prev_pose.C - s.cur_pose.C);
  s.n = s.prev_pose.R_wc.transpose() * Eigen::Vector3d(0, 0, -1);
  s.d = s.prev_pose.C.z();
  s.H = s.R + s.t * s.n.transpose() / s.d;
  s.H /= s.H(2, 2);
  const double hx = 0.5 * sp.width_px / sp.f_px, hy = 0.5 * sp.height_px / sp.f_px;
  // Two draws, y before x (see random_rotation).
  auto noise2 = [&] {
    const double y = noise(rng);
    return Eigen::Vector2d(noise(rng), y);
  };
  auto uniform2 = [&] {
    const double y = (2 * u01(rng) - 1) * hy;
    return Eigen::Vector2d((2 * u01(rng) - 1) * hx, y);
  };
  auto in_img = [&](const Eigen::Vector2d& e) { return std::fabs(e.x()) < hx && std::fabs(e.y()) < hy; };
  auto proj = [&](const CameraPose& p, const Eigen::Vector3d& Xw, Eigen::Vector2d& e) {
    const Eigen::Vector3d Xc = p.to_cam(Xw);
    if (Xc.z() < 0.5) return false;
    e = Xc.head<2>() / Xc.z();
    return in_img(e);
  };
  // Random ground point seen by the previous camera.
  auto ground_point = [&](Eigen::Vector3d& Xw) {
    for (int tries = 0; tries < 100; ++tries) {
      const Eigen::Vector2d e = uniform2();
      const Eigen::Vector3d ray = s.prev_pose.R_wc * Eigen::Vector3d(e.x(), e.y(), 1.0);
      if (ray.z() > -1e-3) continue;
      const double lam = -s.prev_pose.C.z() / ray.z();
      if (lam > 400) continue;
      Xw = s.prev_pose.C + lam * ray;
      return true;
    }
    return false;
  };
  auto add = [&](const Eigen::Vector3d& Xp, const Eigen::Vector3d& Xc, PointClass cls, double hm, int obj) {
    Correspondence c;
    if (!proj(s.prev_pose, Xp, c.prev_true) || !proj(s.cur_pose, Xc, c.cur_true)) return false;
    c.prev = c.prev_true + noise2();
    c.cur = c.cur_true + noise2();
    c.cls = cls;
    c.height_m = hm;
    c.object = obj;
    s.pts.push_back(c);
    return true;
  };
  for (int i = 0, guard = 0; i < sp.n_ground && guard < 100 * sp.n_ground; ++guard) {
    Eigen::Vector3d X;
    if (ground_point(X) && add(X, X, PointClass::kGround, 0, -1)) ++i;
  }
  // Structure: poles of random height; points along the pole (and a box footprint jitter).
  for (int i = 0, guard = 0; i < sp.n_structure && guard < 200 * sp.n_structure + 200; ++guard) {
    Eigen::Vector3d base;
    if (!ground_point(base)) continue;
    const double top = sp.min_structure_m + u01(rng) * (sp.max_structure_m - sp.min_structure_m);
    const int per = 4;
    for (int k = 0; k < per && i < sp.n_structure; ++k) {
      const double z = sp.min_structure_m + u01(rng) * (top - sp.min_structure_m);
      const double dy = (u01(rng) - 0.5) * 2;  // y first: see random_rotation
      const Eigen::Vector3d X = base + Eigen::Vector3d((u01(rng) - 0.5) * 2, dy, z);
      if (add(X, X, PointClass::kStructure, z, -1)) ++i;
    }
  }
  // Moving targets: car-sized boxes (4.5 x 1.8 x 1.5 m) on the ground.
  for (int obj = 0; obj < sp.n_targets && sp.n_mover > 0; ++obj) {
    Eigen::Vector3d centre;
    if (!ground_point(centre)) continue;
    Eigen::Vector3d v = sp.target_velocity_mps;
    if (sp.random_target_velocity) {
      const double a = u01(rng) * 2 * M_PI, m = 3 + 9 * u01(rng);
      v = Eigen::Vector3d(m * std::cos(a), m * std::sin(a), 0);
    }
    const int want = sp.n_mover / sp.n_targets;
    for (int i = 0, guard = 0; i < want && guard < 200 * want; ++guard) {
      Eigen::Vector3d off;  // z, y, x: see random_rotation
      off.z() = u01(rng) * 1.5;
      off.y() = (u01(rng) - 0.5) * 4.5;
      off.x() = (u01(rng) - 0.5) * 1.8;
      const Eigen::Vector3d Xp = centre + off;
      if (add(Xp, Xp + v * sp.dt_s, PointClass::kMover, off.z(), obj)) ++i;
    }
  }
  for (int i = 0; i < sp.n_outlier; ++i) {
    Correspondence c;
    c.prev_true = uniform2();
    c.cur_true = uniform2();
    c.prev = c.prev_true;
    c.cur = c.cur_true;
    c.cls = PointClass::kOutlier;
    s.pts.push_back(c);
  }
  // Shuffle so that classes are interleaved (RANSAC must not rely on order).
  std::shuffle(s.pts.begin(), s.pts.end(), rng);
  return s;
}

inline double rotation_angle_deg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const double c = std::clamp(((A.transpose() * B).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace kestrel::test
