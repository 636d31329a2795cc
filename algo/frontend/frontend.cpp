#include "algo/frontend/frontend.h"

#include <algorithm>
#include <cmath>
#include <span>

#include <Eigen/LU>

namespace kestrel::algo {

const char* to_string(FrontendStatus s) {
  switch (s) {
    case FrontendStatus::kOk: return "ok";
    case FrontendStatus::kFirstFrame: return "first frame";
    case FrontendStatus::kNotInitialized: return "not initialized";
    case FrontendStatus::kInvalidParams: return "invalid params";
    case FrontendStatus::kBadImage: return "bad image";
    case FrontendStatus::kBadTime: return "bad time";
    case FrontendStatus::kTooFewFeatures: return "too few features";
    case FrontendStatus::kHomographyFailed: return "homography failed";
    case FrontendStatus::kEssentialFailed: return "essential failed";
    case FrontendStatus::kAllMoving: return "all moving";
    case FrontendStatus::kSegmentationFailed: return "segmentation failed";
    case FrontendStatus::kNonFinite: return "non-finite";
  }
  return "?";
}

namespace {
bool finite_pos(double v) { return std::isfinite(v) && v > 0; }

// Fixed design choices of the front end (not tunables: no configuration sets them).
// A cluster of moving features wider or taller than this is not one target (clustering.h).
constexpr double kMaxClusterExtentPx = 200.0;
// The tracker is asked for denser features within this radius of every moving feature (small
// targets need several) and of request_density()'s points.
constexpr double kDensifyRadiusPx = 40.0;
// Without an attitude, a coarse "down" prior still resolves the plane's two-fold ambiguity (E's
// solution vs its homography twin, algo/motion_seg; E alone picks the wrong one in a share of
// the frames and the followed car then looks static): the plane normal of the previous frames,
// else the mount's nominal down for a level vehicle (q_body_cam). A frame's normal is kept as
// history only within kMountNormalToleranceDeg of the nominal one (so a wrong twin cannot lock
// in) and expires after kHistoryNormalMaxFrames frames.
constexpr double kMountNormalToleranceDeg = 60.0;
constexpr int kHistoryNormalMaxFrames = 10;
}  // namespace

FrontendStatus Frontend::init(const FrontendParams& p, const CameraModel& cam) {
  initialized_ = false;
  if (!cam.valid()) return FrontendStatus::kInvalidParams;
  const bool ok = finite_pos(p.homography_threshold_px) && finite_pos(p.essential_threshold_px) &&
                  finite_pos(p.eta1_sigmas) && finite_pos(p.eta1_min_px) && finite_pos(p.eta2_px) &&
                  finite_pos(p.noise_min_px) &&
                  finite_pos(p.cluster_radius_px) && std::isfinite(p.cluster_far_px) && p.cluster_far_px >= 0 &&
                  finite_pos(p.cluster_flow_tol_px) && p.cluster_box_weight >= 0 && p.cluster_box_weight <= 1 &&
                  p.min_cluster_size >= 1 && p.min_features >= 5 &&
                  std::isfinite(p.min_inlier_fraction) && p.min_inlier_fraction >= 0 && p.min_inlier_fraction <= 1 &&
                  std::isfinite(p.max_moving_fraction) && p.max_moving_fraction > 0 && p.max_moving_fraction <= 1 &&
                  p.q_body_cam.coeffs().allFinite() &&
                  std::abs(p.q_body_cam.norm() - 1.f) < 1e-3f;
  if (!ok) return FrontendStatus::kInvalidParams;
  p_ = p;
  cam_ = cam;
  const double npp = cam.normalized_per_pixel();
  p_.features.width = cam.intrinsics().width;
  p_.features.height = cam.intrinsics().height;
  p_.homography.threshold = p.homography_threshold_px * npp;
  p_.essential.threshold = p.essential_threshold_px * npp;
  p_.seg.eta1 = p.eta1_min_px * npp;
  p_.seg.eta2 = p.eta2_px * npp;
  p_.seg.noise_sigma = p.noise_min_px * npp;
  sigma_r_ = -1;
  if (tracker_.init(p_.features) != FeatureStatus::kOk) return FrontendStatus::kInvalidParams;
  const CameraIntrinsics& k = cam.intrinsics();
  K_ << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  Kinv_ = K_.inverse();
  have_prev_ = false;
  att_prev_ = Attitude{};
  n_hist_age_ = -1;
  initialized_ = true;
  return FrontendStatus::kOk;
}

void Frontend::reset() {
  tracker_.reset();
  have_prev_ = false;
  att_prev_ = Attitude{};
  n_hist_age_ = -1;
  sigma_r_ = -1;
}

bool Frontend::attitude_rotation(const Attitude& a, Eigen::Matrix3d& R) const {
  if (!a.valid || !att_prev_.valid || !a.q_nb.coeffs().allFinite() || !att_prev_.q_nb.coeffs().allFinite()) return false;
  const float n0 = a.q_nb.norm(), n1 = att_prev_.q_nb.norm();
  if (!(std::abs(n0 - 1.f) < 0.01f) || !(std::abs(n1 - 1.f) < 0.01f)) return false;
  const Eigen::Matrix3d Rbc = p_.q_body_cam.normalized().toRotationMatrix().cast<double>();
  const Eigen::Matrix3d Rk = a.q_nb.normalized().toRotationMatrix().cast<double>();
  const Eigen::Matrix3d Rp = att_prev_.q_nb.normalized().toRotationMatrix().cast<double>();
  R = Rbc.transpose() * Rk.transpose() * Rp * Rbc;
  return R.allFinite();
}

FrontendStatus Frontend::finish(FrontendStatus s, FrameMotion& m, MeasurementScan& scan, FrontendDebug* dbg,
                                std::int64_t t0) {
  if (s != FrontendStatus::kOk) {
    m.valid = false;
    m.H.setIdentity();
    scan.z.clear();
  }
  if (dbg) {
    dbg->features.clear();
    for (std::size_t i = 0; i < nc_; ++i) {
      const TrackedFeature& f = tracker_[idx_[i]];
      DebugFeature d;
      d.id = f.id;
      d.prev_px = f.prev_px;
      d.cur_px = f.cur_px;
      d.label = labels_[i];
      d.cluster = -1;
      (void)dbg->features.push_back(d);
    }
    if (s == FrontendStatus::kOk) {
      std::size_t j = 0;
      for (std::size_t i = 0; i < nc_; ++i)
        if (labels_[i] == MotionLabel::kMoving && j < nc_) {
          // moving_idx_ lists the correspondences fed to the clusterer, in order.
          while (j < nc_ && moving_idx_[j] < i) ++j;
          if (j < nc_ && moving_idx_[j] == i) dbg->features[i].cluster = static_cast<std::int16_t>(clusterer_.label(j));
        }
    }
    dbg->n_inliers_h = hres_.num_inliers;
    dbg->n_inliers_e = eres_.num_inliers;
    dbg->h_status = hres_.status;
    dbg->e_status = eres_.status;
    dbg->tracker = tracker_.stats();
  }
  timings_.total_ns = now() - t0;
  return s;
}

FrontendStatus Frontend::process(const cv::Mat& grey, std::int64_t t_ns, const FrontendContext& ctx,
                                 FrameMotion& motion_out, MeasurementScan& scan_out, FrontendDebug* debug,
                                 FeatureObsList* features_out) {
  // A later stage's density request: as around moving features (densify_radius_px), so that a
  // target that stops moving keeps its features.
  if (ctx.keep_density && initialized_ && ctx.keep_density_at.allFinite()) {
    const Eigen::Vector2d px = cam_.project(ctx.keep_density_at.cast<double>());
    if (px.allFinite()) tracker_.request_density(px.cast<float>(), static_cast<float>(kDensifyRadiusPx));
  }
  const FrontendStatus s = process_frame(grey, t_ns, ctx, motion_out, scan_out, debug);
  if (features_out != nullptr) {
    features_out->clear();
    for (std::size_t i = 0; i < nc_ && !features_out->full(); ++i) {
      FeatureObs o;
      o.id = tracker_[idx_[i]].id;
      o.pos = cur_n_[i].cast<float>();
      o.moving = labels_[i] == MotionLabel::kMoving;
      features_out->push_back(o);
    }
  }
  return s;
}

FrontendStatus Frontend::process_frame(const cv::Mat& grey, std::int64_t t_ns, const FrontendContext& ctx,
                                       FrameMotion& motion_out, MeasurementScan& scan_out, FrontendDebug* debug) {
  motion_out.valid = false;
  motion_out.H.setIdentity();
  motion_out.t_ns = t_ns;
  motion_out.dt_ns = 0;
  scan_out.z.clear();
  scan_out.t_ns = t_ns;
  if (debug) {
    debug->features.clear();
    debug->n_moving = debug->n_inliers_h = debug->n_inliers_e = 0;
  }
  if (!initialized_) return FrontendStatus::kNotInitialized;
  if (grey.empty() || grey.type() != CV_8UC1 || grey.dims != 2 || grey.cols != p_.features.width ||
      grey.rows != p_.features.height)
    return FrontendStatus::kBadImage;
  if (have_prev_ && t_ns <= t_prev_ns_) return FrontendStatus::kBadTime;
  timings_ = {};
  const std::int64_t t0 = now();
  nc_ = 0;
  hres_.status = GeometryStatus::kNoConsensus;
  hres_.num_inliers = 0;
  eres_.status = GeometryStatus::kNoConsensus;
  eres_.num_inliers = 0;
  const std::int64_t dt_ns = have_prev_ ? t_ns - t_prev_ns_ : 0;
  const double dt_s = static_cast<double>(dt_ns) * 1e-9;
  motion_out.dt_ns = dt_ns;

  // Context: rotation prior from the attitude pair.
  Eigen::Matrix3d R_att = Eigen::Matrix3d::Identity();
  const bool have_rot = have_prev_ && attitude_rotation(ctx.attitude, R_att);
  Eigen::Matrix3f prior_px;
  const Eigen::Matrix3f* prior = nullptr;
  if (have_rot) {
    prior_px = (K_ * R_att * Kinv_).cast<float>();
    prior = &prior_px;
  }
  const Attitude att_prev = att_prev_;
  att_prev_ = (ctx.attitude.valid && ctx.attitude.q_nb.coeffs().allFinite()) ? ctx.attitude : Attitude{};

  // 1. Features.
  const bool tracked_from_prev = tracker_.has_previous();
  (void)tracker_.process(grey, prior);  // image already validated; a bad prior is ignored inside
  const std::int64_t t1 = now();
  timings_.track_ns = t1 - t0;
  const bool first = !have_prev_ || !tracked_from_prev;
  have_prev_ = true;
  t_prev_ns_ = t_ns;
  if (first) return finish(FrontendStatus::kFirstFrame, motion_out, scan_out, debug, t0);

  // 2. Correspondences in normalized coordinates.
  for (std::size_t i = 0; i < tracker_.size() && nc_ < kMaxFeatures; ++i) {
    const TrackedFeature& f = tracker_[i];
    if (f.age == 0) continue;
    Eigen::Vector2d a, b;
    if (cam_.unproject(f.prev_px.cast<double>(), a) != CameraStatus::kOk) continue;
    if (cam_.unproject(f.cur_px.cast<double>(), b) != CameraStatus::kOk) continue;
    prev_n_[nc_] = a;
    cur_n_[nc_] = b;
    idx_[nc_] = static_cast<std::uint16_t>(i);
    labels_[nc_] = MotionLabel::kUnknown;
    ++nc_;
  }
  const std::int64_t t2 = now();
  timings_.undistort_ns = t2 - t1;
  if (nc_ < static_cast<std::size_t>(p_.min_features)) return finish(FrontendStatus::kTooFewFeatures, motion_out, scan_out, debug, t0);
  const std::span<const Eigen::Vector2d> prev(prev_n_.data(), nc_), cur(cur_n_.data(), nc_);

  // 3. Homography H_{k-1}^k.
  const GeometryStatus hs = estimate_homography(prev, cur, p_.homography, hres_);
  const std::int64_t t3 = now();
  timings_.homography_ns = t3 - t2;
  if (hs != GeometryStatus::kOk) return finish(FrontendStatus::kHomographyFailed, motion_out, scan_out, debug, t0);
  if (!hres_.H.allFinite()) return finish(FrontendStatus::kNonFinite, motion_out, scan_out, debug, t0);
  if (static_cast<double>(hres_.num_inliers) < p_.min_inlier_fraction * static_cast<double>(nc_))
    return finish(FrontendStatus::kHomographyFailed, motion_out, scan_out, debug, t0);
  update_thresholds(prev, cur, debug);
  // The vehicle's motion as the classifier sees it.
  const Eigen::Matrix3d Rbc = p_.q_body_cam.normalized().toRotationMatrix().cast<double>();
  MotionContext mc;
  if (ctx.height.valid && std::isfinite(ctx.height.height_m) && ctx.height.height_m > 0) {
    mc.height_m = ctx.height.height_m;
    mc.height_valid = true;
  }
  if (have_rot) {
    mc.R_prior = R_att;
    mc.rotation_valid = true;
  }
  if (att_prev.valid && att_prev.q_nb.coeffs().allFinite() && std::abs(att_prev.q_nb.norm() - 1.f) < 0.01f) {
    const Eigen::Matrix3d Rp = att_prev.q_nb.normalized().toRotationMatrix().cast<double>();
    mc.ground_normal_cam = (Rbc.transpose() * Rp.transpose() * Eigen::Vector3d::UnitZ()).normalized();
    mc.normal_valid = mc.ground_normal_cam.allFinite();
    if (ctx.velocity_valid && ctx.velocity_ned_mps.allFinite()) {
      mc.velocity_cam_mps = Rbc.transpose() * Rp.transpose() * ctx.velocity_ned_mps.cast<double>();
      mc.dt_s = dt_s;
      mc.velocity_valid = true;
    }
  }

  // 4. Essential matrix on every correspondence (the classifier takes E only for the same
  //    spans as H).
  const EssentialResult* e = nullptr;
  if (p_.use_essential) {
    const GeometryStatus es = estimate_essential(prev, cur, p_.essential, eres_);
    if (es == GeometryStatus::kOk && eres_.E.allFinite()) {
      e = &eres_;
    } else if (p_.require_essential) {
      timings_.essential_ns = now() - t3;
      return finish(FrontendStatus::kEssentialFailed, motion_out, scan_out, debug, t0);
    }
  }
  const std::int64_t t4 = now();
  timings_.essential_ns = t4 - t3;

  // 5. Moving / non-moving classification (mc: built above, from the attitude pair).
  // No attitude: a coarse "down" prior (previous frames' plane normal, else the mount's nominal).
  const Eigen::Vector3d nominal_down = (Rbc.transpose() * Eigen::Vector3d::UnitZ()).normalized();
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  if (!mc.normal_valid) {
    const bool hist = n_hist_age_ >= 0 && n_hist_age_ <= kHistoryNormalMaxFrames;
    mc.ground_normal_cam = hist ? n_hist_ : nominal_down;
    mc.normal_valid = true;
    mc.normal_coarse = true;
  }
  MotionSegStats st;
  const MotionSegStatus ss =
      classify_motion(prev, cur, hres_, e, p_.seg, mc, std::span<MotionLabel>(labels_.data(), nc_), &st);
  const std::int64_t t5 = now();
  timings_.classify_ns = t5 - t4;
  if (debug) debug->seg_status = ss;
  if (n_hist_age_ >= 0 && n_hist_age_ < 1000000) ++n_hist_age_;
  if (ss == MotionSegStatus::kOk && st.source == ParallaxSource::kEssential && st.normal.allFinite() &&
      st.normal.norm() > 0.5 && st.normal.normalized().dot(nominal_down) >= std::cos(kMountNormalToleranceDeg * kDegToRad)) {
    n_hist_ = st.normal.normalized();
    n_hist_age_ = 0;
  }
  if (ss == MotionSegStatus::kNoHomography) return finish(FrontendStatus::kHomographyFailed, motion_out, scan_out, debug, t0);
  if (ss == MotionSegStatus::kSizeMismatch || ss == MotionSegStatus::kInvalidParams)
    return finish(FrontendStatus::kSegmentationFailed, motion_out, scan_out, debug, t0);
  std::size_t n_moving = 0, n_known = 0;
  for (std::size_t i = 0; i < nc_; ++i) {
    if (labels_[i] == MotionLabel::kMoving) ++n_moving;
    if (labels_[i] != MotionLabel::kUnknown) ++n_known;
  }
  if (debug) debug->n_moving = n_moving;
  if (n_moving > 0 && static_cast<double>(n_moving) <= p_.max_moving_fraction * static_cast<double>(n_known))
    for (std::size_t i = 0; i < nc_; ++i)
      if (labels_[i] == MotionLabel::kMoving)
        tracker_.request_density(tracker_[idx_[i]].cur_px, static_cast<float>(kDensifyRadiusPx));
  if (n_known < static_cast<std::size_t>(p_.min_features)) return finish(FrontendStatus::kTooFewFeatures, motion_out, scan_out, debug, t0);
  if (static_cast<double>(n_moving) > p_.max_moving_fraction * static_cast<double>(n_known))
    return finish(FrontendStatus::kAllMoving, motion_out, scan_out, debug, t0);

  // 6. Measurements.
  const double npp = cam_.normalized_per_pixel();
  std::size_t nm = 0;
  for (std::size_t i = 0; i < nc_; ++i) {
    if (labels_[i] != MotionLabel::kMoving) continue;
    const Eigen::Vector3d hp = hres_.H * Eigen::Vector3d(prev_n_[i].x(), prev_n_[i].y(), 1.0);
    if (!(std::abs(hp.z()) > 1e-12)) continue;
    const Eigen::Vector2d flow = cur_n_[i] - hp.head<2>() / hp.z();
    if (!flow.allFinite()) continue;
    moving_[nm].pos = cur_n_[i].cast<float>();
    moving_[nm].flow = flow.cast<float>();
    moving_idx_[nm] = static_cast<std::uint16_t>(i);
    ++nm;
  }
  for (std::size_t j = nm; j < nc_; ++j) moving_idx_[j] = 0xFFFF;
  ClusterParams cp;
  cp.radius = static_cast<float>(p_.cluster_radius_px * npp);
  cp.far_radius = static_cast<float>(p_.cluster_far_px * npp);
  cp.flow_tol = static_cast<float>(p_.cluster_flow_tol_px * npp);
  cp.box_weight = static_cast<float>(p_.cluster_box_weight);
  cp.min_size = p_.min_cluster_size;
  cp.max_extent = static_cast<float>(kMaxClusterExtentPx * npp);
  cp.cov_floor = static_cast<float>(p_.seg.noise_sigma * p_.seg.noise_sigma);
  clusterer_.run(moving_.data(), nm, static_cast<float>(dt_s), cp, scan_out);
  timings_.measure_ns = now() - t5;

  motion_out.H = hres_.H / hres_.H(2, 2);
  if (!motion_out.H.allFinite()) return finish(FrontendStatus::kNonFinite, motion_out, scan_out, debug, t0);
  motion_out.valid = true;
  return finish(FrontendStatus::kOk, motion_out, scan_out, debug, t0);
}

void Frontend::update_thresholds(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                 FrontendDebug* debug) {
  constexpr double kRayleighMedian = 1.1774100225154747;  // sqrt(2 ln 2)
  constexpr double kAlpha = 0.2;                          // smoothing over frames
  std::size_t n = 0;
  for (std::size_t i = 0; i < nc_; ++i) {
    if (!hres_.inlier[i]) continue;
    const double e = homography_transfer_error(hres_.H, prev[i], cur[i]);
    if (std::isfinite(e)) resid_[n++] = e;
  }
  if (n >= static_cast<std::size_t>(p_.min_features)) {
    std::nth_element(resid_.begin(), resid_.begin() + static_cast<std::ptrdiff_t>(n / 2), resid_.begin() + static_cast<std::ptrdiff_t>(n));
    const double s = resid_[n / 2] / kRayleighMedian;
    sigma_r_ = sigma_r_ < 0 ? s : sigma_r_ + kAlpha * (s - sigma_r_);
  }
  if (sigma_r_ >= 0) {
    const double npp = cam_.normalized_per_pixel();
    p_.seg.eta1 = std::max(p_.eta1_min_px * npp, p_.eta1_sigmas * sigma_r_);
    p_.seg.noise_sigma = std::max(p_.noise_min_px * npp, sigma_r_ / std::sqrt(2.0));
  }
  if (debug) {
    const double ppn = 1.0 / cam_.normalized_per_pixel();
    debug->residual_px = std::max(0.0, sigma_r_) * ppn;
    debug->eta1_px = p_.seg.eta1 * ppn;
    debug->noise_px = p_.seg.noise_sigma * ppn;
  }
}


}  // namespace kestrel::algo
