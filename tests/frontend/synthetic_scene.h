// Synthetic aerial scene for the feature-tracker / front-end tests and the front-end benchmark.
// A pinhole camera (no distortion) flies over a flat textured ground (plane z = 0 of a
// z-down world) and sees it through the exact plane homography
//   G_k = K [r1 r2 t] A^-1   (ground-texture pixel -> image pixel of frame k),
// so the true inter-frame homography in normalized coordinates is
//   H_{k-1}^k = K^-1 G_k G_{k-1}^-1 K   (scaled to H(2,2) = 1).
// Targets are textured rectangles pasted into the ground texture at integer texel positions
// that advance by an integer texel velocity per frame (they move ON the plane, so their image
// is also a plane image). Everything is seeded (std::mt19937); header-only test support.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace kestrel::test {

// Smoothed multi-scale noise in [0, 255]: blobs with corners everywhere.
inline cv::Mat make_texture(int w, int h, std::uint32_t seed, double contrast = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  auto noise = [&](int ww, int hh) {
    cv::Mat m(hh, ww, CV_32F);
    for (int y = 0; y < hh; ++y)
      for (int x = 0; x < ww; ++x) m.at<float>(y, x) = u(rng);
    return m;
  };
  // Octaves of value noise (cell sizes 64 .. 2 texels), roughly 1/f like real ground.
  cv::Mat sum = cv::Mat::zeros(h, w, CV_32F);
  const int cells[] = {64, 32, 16, 8, 4, 2};
  const float weight[] = {1.0f, 0.9f, 0.8f, 0.65f, 0.5f, 0.35f};
  for (int o = 0; o < 6; ++o) {
    cv::Mat n = noise(std::max(2, w / cells[o] + 2), std::max(2, h / cells[o] + 2)), up;
    cv::resize(n, up, cv::Size(n.cols * cells[o], n.rows * cells[o]), 0, 0, cv::INTER_CUBIC);
    sum += weight[o] * up(cv::Rect(0, 0, w, h));
  }
  cv::GaussianBlur(sum, sum, cv::Size(0, 0), 0.8);
  cv::Scalar mean, sd;
  cv::meanStdDev(sum, mean, sd);
  cv::Mat out;
  sum.convertTo(out, CV_8U, 55.0 * contrast / std::max(1e-6, sd[0]), 128.0 - 55.0 * contrast * mean[0] / std::max(1e-6, sd[0]));
  return out;
}

struct SceneTarget {
  cv::Mat tex;              // CV_8U texture
  Eigen::Vector2i pos0;     // top-left texel at frame 0
  Eigen::Vector2i vel;      // texels per frame
  Eigen::Vector2i pos(int k) const { return pos0 + k * vel; }
};

struct SceneParams {
  int width = 640, height = 480;
  double hfov_deg = 65.0;
  double height_m = 40.0;
  double cam_speed_px = 6.0;      // ground image motion per frame from translation (pixels)
  double yaw_rate_deg = 0.6;      // per frame
  double tilt_deg = 8.0;          // camera tilt from nadir (constant plus a slow wobble)
  double wobble_deg = 1.0;
  int n_targets = 2;
  int target_w = 46, target_h = 26;  // texels (~image pixels)
  int target_speed = 4;             // texels per frame on the ground, RELATIVE to the camera's ground track
  bool targets_follow_camera = true;  // add the camera's ground velocity (targets stay in view)
  double noise_sigma = 1.0;         // grey levels of sensor noise
  std::uint32_t seed = 7;
};

class SyntheticScene {
 public:
  explicit SyntheticScene(const SceneParams& p) : p_(p), rng_(p.seed * 7919u + 1u) {
    f_ = 0.5 * p.width / std::tan(0.5 * p.hfov_deg * M_PI / 180.0);
    K_ << f_, 0, 0.5 * (p.width - 1), 0, f_, 0.5 * (p.height - 1), 0, 0, 1;
    tw_ = 4 * p.width;
    th_ = 4 * p.width;
    ground_ = make_texture(tw_, th_, p.seed);
    work_ = ground_.clone();
    s_ = f_ / p.height_m;  // texels per metre = image pixels per metre at nadir
    A_ << s_, 0, 0.5 * tw_, 0, s_, 0.5 * th_, 0, 0, 1;
    std::mt19937 r(p.seed + 99);
    for (int i = 0; i < p.n_targets; ++i) {
      SceneTarget t;
      t.tex = make_texture(p.target_w, p.target_h, p.seed * 31u + 17u * static_cast<std::uint32_t>(i) + 5u, 1.6);
      const double ang = (i == 0 ? 0.3 : 2.2 + 0.7 * i);
      // The camera's ground track advances cam_speed_px * (0.8, 0.6) texels per frame (pose()).
      const double cu = p.targets_follow_camera ? 0.8 * p.cam_speed_px : 0.0;
      const double cv = p.targets_follow_camera ? 0.6 * p.cam_speed_px : 0.0;
      t.vel = Eigen::Vector2i(static_cast<int>(std::lround(cu + p.target_speed * std::cos(ang))),
                              static_cast<int>(std::lround(cv + p.target_speed * std::sin(ang))));
      // Start upstream of the point the camera looks at (they cross the view over ~30 frames),
      // offset sideways per target.
      const double side = 55.0 + 20.0 * (i / 2);  // targets 0/1 move in opposite directions
      const double ux = std::cos(ang), uy = std::sin(ang);
      const double sx = -60.0 * ux - side * uy, sy = -60.0 * uy + side * ux;
      t.pos0 = Eigen::Vector2i(static_cast<int>(0.5 * tw_ + sx) - p.target_w / 2, static_cast<int>(0.5 * th_ + sy) - p.target_h / 2);
      targets_.push_back(t);
    }
  }

  const SceneParams& params() const { return p_; }
  const Eigen::Matrix3d& K() const { return K_; }
  double focal() const { return f_; }
  const std::vector<SceneTarget>& targets() const { return targets_; }

  // Camera pose of frame k: world (x north, y east, z down), ground z = 0.
  void pose(int k, Eigen::Matrix3d& R_cw, Eigen::Vector3d& C) const {
    const double yaw = (p_.yaw_rate_deg * k) * M_PI / 180.0;
    const double tilt = (p_.tilt_deg + p_.wobble_deg * std::sin(0.21 * k)) * M_PI / 180.0;
    // Nadir camera: x_cam = east, y_cam = south (-north), z_cam = down.
    Eigen::Matrix3d R0;
    R0 << 0, 1, 0, -1, 0, 0, 0, 0, 1;
    const Eigen::Matrix3d Ryaw = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d Rtilt = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
    R_cw = Rtilt * R0 * Ryaw.transpose();
    const double v = p_.cam_speed_px * p_.height_m / f_;  // metres per frame
    C = Eigen::Vector3d(v * k * 0.8 + 1.5 * std::sin(0.13 * k), v * k * 0.6, -p_.height_m);
  }

  // Ground-texel -> image-pixel homography of frame k.
  Eigen::Matrix3d G(int k) const {
    Eigen::Matrix3d R;
    Eigen::Vector3d C;
    pose(k, R, C);
    Eigen::Matrix3d P;
    P.col(0) = R.col(0);
    P.col(1) = R.col(1);
    P.col(2) = -R * C;
    return K_ * P * A_.inverse();
  }
  // True H_{k-1}^k in normalized coordinates, H(2,2) = 1.
  Eigen::Matrix3d H_norm(int k) const {
    Eigen::Matrix3d H = K_.inverse() * G(k) * G(k - 1).inverse() * K_;
    return H / H(2, 2);
  }
  Eigen::Matrix3d H_px(int k) const {
    Eigen::Matrix3d H = G(k) * G(k - 1).inverse();
    return H / H(2, 2);
  }

  static Eigen::Vector2d apply(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
    const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
    return q.head<2>() / q.z();
  }

  // Image-pixel corners of target i in frame k (tl, tr, br, bl).
  std::array<Eigen::Vector2d, 4> target_corners(int i, int k) const {
    const auto& t = targets_[i];
    const Eigen::Vector2d o = t.pos(k).cast<double>() - Eigen::Vector2d(0.5, 0.5);
    const Eigen::Matrix3d g = G(k);
    return {apply(g, o), apply(g, o + Eigen::Vector2d(t.tex.cols, 0)), apply(g, o + Eigen::Vector2d(t.tex.cols, t.tex.rows)),
            apply(g, o + Eigen::Vector2d(0, t.tex.rows))};
  }
  Eigen::Vector2d target_center_px(int i, int k) const {
    const auto& t = targets_[i];
    return apply(G(k), t.pos(k).cast<double>() + Eigen::Vector2d(0.5 * t.tex.cols - 0.5, 0.5 * t.tex.rows - 0.5));
  }
  // Signed inside test of a convex quad with a margin (positive margin shrinks it).
  static bool inside_quad(const std::array<Eigen::Vector2d, 4>& q, const Eigen::Vector2d& p, double margin) {
    int sign = 0;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d a = q[i], b = q[(i + 1) % 4];
      const Eigen::Vector2d e = b - a;
      const double cr = (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / e.norm();
      const int s = cr > 0 ? 1 : -1;
      if (sign == 0) sign = s;
      if (s != sign || std::abs(cr) < margin) return false;
    }
    return true;
  }
  // -1: target i whose footprint holds the point in frame k (with margin), else -1.
  int target_at(int k, const Eigen::Vector2d& px, double margin = 0.0) const {
    for (int i = 0; i < static_cast<int>(targets_.size()); ++i)
      if (inside_quad(target_corners(i, k), px, margin)) return i;
    return -1;
  }

  // Renders frame k into out (CV_8UC1, allocated here; tests only).
  void render(int k, cv::Mat& out) {
    ground_.copyTo(work_);
    for (const auto& t : targets_) {
      const Eigen::Vector2i p = t.pos(k);
      if (p.x() < 0 || p.y() < 0 || p.x() + t.tex.cols > tw_ || p.y() + t.tex.rows > th_) continue;
      t.tex.copyTo(work_(cv::Rect(p.x(), p.y(), t.tex.cols, t.tex.rows)));
    }
    const Eigen::Matrix3d g = G(k);
    cv::Mat gm(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) gm.at<double>(r, c) = g(r, c);
    cv::warpPerspective(work_, out, gm, cv::Size(p_.width, p_.height), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    if (p_.noise_sigma > 0) {
      std::normal_distribution<float> n(0.f, static_cast<float>(p_.noise_sigma));
      for (int y = 0; y < out.rows; ++y) {
        std::uint8_t* r = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < out.cols; ++x) r[x] = cv::saturate_cast<std::uint8_t>(r[x] + n(rng_));
      }
    }
  }

 private:
  SceneParams p_;
  std::mt19937 rng_;
  double f_ = 0, s_ = 0;
  int tw_ = 0, th_ = 0;
  Eigen::Matrix3d K_, A_;
  cv::Mat ground_, work_;
  std::vector<SceneTarget> targets_;
};

}  // namespace kestrel::test
