// Synthetic scenes for the R-RANSAC tracker tests: point targets with scripted trajectories in
// normalized image coordinates, detection probability P_D, Gaussian measurement noise, uniform
// clutter inside the field of view, and (optionally) a moving camera whose frames are related
// to a reference ground frame by known homographies W_k. Scoring with CLEAR-MOT (good tracks
// only). Test code: std::vector / std::function are fine here (never inside an armed guard).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "algo/mtt/tracker.h"
#include "tests/support/clear_mot/clear_mot.h"

namespace kestrel::test::mtt {

using algo::FrameMotion;
using algo::Measurement;
using algo::MeasurementScan;
using algo::TrackList;
using algo::mtt::Tracker;
using algo::mtt::TrackerParams;

// Position of a target at time t_s in the reference frame; false while it does not exist.
using Trajectory = std::function<bool(double t_s, Eigen::Vector2d& p)>;

inline Trajectory constant_velocity(Eigen::Vector2d p0, Eigen::Vector2d v, double t0 = 0, double t1 = 1e9) {
  return [=](double t, Eigen::Vector2d& p) {
    if (t < t0 || t > t1) return false;
    p = p0 + v * (t - t0);
    return true;
  };
}

struct SceneConfig {
  double rate_hz = 30.0;
  int scans = 300;
  double pd = 0.9;
  double sigma = 0.005;
  int clutter = 10;                          // uniform points per scan
  Eigen::Vector2d fov_min{-0.6, -0.45};
  Eigen::Vector2d fov_max{0.6, 0.45};
  double match_threshold = 0.03;             // CLEAR-MOT distance threshold
  std::uint32_t seed = 1;
  // Camera: W(k) maps reference-frame coordinates to frame k (identity: static camera).
  std::function<Eigen::Matrix3d(int k)> camera;
};

inline Eigen::Vector2d apply_h(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.head<2>() / q.z();
}

struct SceneResult {
  MotSummary mot;
  double mean_frames_to_good = 0;
  std::size_t never_tracked = 0;
  std::size_t false_good_tracks = 0;
  std::size_t ids_issued = 0;
  std::vector<std::size_t> hyps_per_object;  // distinct good-track IDs per target
  algo::mtt::TrackerStats stats;
  std::vector<std::vector<std::uint32_t>> ids_per_scan;  // good IDs reported per scan
  std::vector<std::vector<int>> visible_per_scan;         // visible targets per scan
};

// Runs `targets` through a tracker built from `params` (FOV overwritten by the scene's) and
// scores the good tracks.
inline SceneResult run_scene(TrackerParams params, const SceneConfig& cfg, const std::vector<Trajectory>& targets,
                             std::function<void(int k, const TrackList&, const std::vector<MotPoint>& truth)> on_scan = {}) {
  params.fov_min = cfg.fov_min.cast<float>();
  params.fov_max = cfg.fov_max.cast<float>();
  auto tracker = std::make_unique<Tracker>(params);
  std::mt19937 rng(cfg.seed);
  std::normal_distribution<double> noise(0.0, cfg.sigma);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  ClearMot mot(cfg.match_threshold);
  SceneResult res;
  MeasurementScan scan;
  TrackList out;
  Eigen::Matrix3d W_prev = Eigen::Matrix3d::Identity();
  const std::int64_t dt_ns = static_cast<std::int64_t>(std::llround(1e9 / cfg.rate_hz));
  for (int k = 0; k < cfg.scans; ++k) {
    const double t = k / cfg.rate_hz;
    const Eigen::Matrix3d W = cfg.camera ? cfg.camera(k) : Eigen::Matrix3d::Identity();
    scan.t_ns = 1'000'000'000LL + k * dt_ns;
    scan.z.clear();
    std::vector<MotPoint> truth;
    std::vector<int> visible;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      Eigen::Vector2d p;
      if (!targets[i](t, p)) continue;
      p = apply_h(W, p);
      if ((p.array() < cfg.fov_min.array()).any() || (p.array() > cfg.fov_max.array()).any()) continue;
      truth.push_back({static_cast<std::uint32_t>(i + 1), p.x(), p.y()});
      visible.push_back(static_cast<int>(i));
      if (u01(rng) >= cfg.pd) continue;
      Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(p.x() + noise(rng)), static_cast<float>(p.y() + noise(rng)));
      m.cov = Eigen::Matrix2f::Identity() * static_cast<float>(cfg.sigma * cfg.sigma);
      m.box = algo::Box{m.pos.x() - 0.02f, m.pos.y() - 0.02f, m.pos.x() + 0.02f, m.pos.y() + 0.02f};
      (void)scan.z.push_back(m);
    }
    for (int c = 0; c < cfg.clutter; ++c) {
      Measurement m;
      m.pos = Eigen::Vector2f(static_cast<float>(cfg.fov_min.x() + u01(rng) * (cfg.fov_max.x() - cfg.fov_min.x())),
                              static_cast<float>(cfg.fov_min.y() + u01(rng) * (cfg.fov_max.y() - cfg.fov_min.y())));
      m.cov = Eigen::Matrix2f::Identity() * static_cast<float>(cfg.sigma * cfg.sigma);
      m.box = algo::Box{m.pos.x() - 0.02f, m.pos.y() - 0.02f, m.pos.x() + 0.02f, m.pos.y() + 0.02f};
      if (scan.z.push_back(m) != rt::Status::kOk) break;
    }
    // Shuffle so that the order does not tell targets from clutter.
    for (std::size_t i = scan.z.size(); i > 1; --i) std::swap(scan.z[i - 1], scan.z[rng() % i]);
    FrameMotion motion;
    motion.t_ns = scan.t_ns;
    motion.dt_ns = dt_ns;
    motion.valid = k > 0;
    motion.H = W * W_prev.inverse();
    motion.H /= motion.H(2, 2);
    W_prev = W;
    (void)tracker->step(scan, motion, out);
    if (on_scan) on_scan(k, out, truth);
    std::vector<MotPoint> hyps;
    std::vector<std::uint32_t> ids;
    for (const auto& tr : out.tracks) {
      if (!tr.good) continue;
      hyps.push_back({tr.id, tr.pos.x(), tr.pos.y()});
      ids.push_back(tr.id);
    }
    mot.add_frame(truth, hyps);
    res.ids_per_scan.push_back(ids);
    res.visible_per_scan.push_back(visible);
  }
  res.mot = mot.summary();
  res.mean_frames_to_good = mot.mean_frames_to_first_match();
  res.never_tracked = mot.objects_never_matched();
  res.false_good_tracks = mot.false_hypotheses(0.5);
  res.stats = tracker->stats();
  res.ids_issued = res.stats.ids_issued;
  for (std::size_t i = 0; i < targets.size(); ++i) res.hyps_per_object.push_back(mot.hypotheses_of_object(static_cast<std::uint32_t>(i + 1)));
  return res;
}

// Tracker parameters of the quality tests: the documented defaults.
inline TrackerParams test_params() { return TrackerParams{}; }

}  // namespace kestrel::test::mtt
