// Visual front end (the paper's Fig. 1 "Visual Front End" block and Section of that name):
//   grey frame k -> KLT features (algo/features) -> undistortion to normalized coordinates
//   (algo/camera) -> homography H_{k-1}^k by RANSAC (Eq. 3-4, algo/geometry) -> essential
//   matrix by 5-point RANSAC (Eq. 9) -> moving / non-moving classification (M_k^in / M_k^out
//   with eta1, M_k^moving with eta2, or the plane+parallax classifier; algo/motion_seg) ->
//   target measurements: clusters of moving features (algo/frontend/clustering.h).
// Outputs FrameMotion (H in normalized coordinates, valid flag, t, dt) and a MeasurementScan
// for the tracker. Every failure (bad image, dt <= 0, too few features, uniform image, every
// feature moving, homography / essential / classifier failure, non-finite values) returns a
// defined FrontendStatus with FrameMotion.valid = false and an empty scan: never an exception,
// never NaN. The optional attitude seeds LK with the rotation homography K R K^-1 and the
// classifier with the rotation prior; the optional height / velocity feed the classifier.
// Profiling: FrontendParams::now_ns (a clock the app injects; algo has none) fills per-stage
// times in FrontendTimings. Allocation-free after init(); capacity kMaxFeatures features,
// kMaxMeasurements measurements.
#pragma once
#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "algo/features/feature_tracker.h"
#include "algo/frontend/clustering.h"
#include "algo/geometry/essential.h"
#include "algo/geometry/homography.h"
#include "algo/motion_seg/motion_seg.h"
#include "algo/types/types.h"
#include "rtos_shim/containers/static_vector.h"
#include "rtos_shim/containers/param_table.h"

namespace kestrel::algo {

enum class FrontendStatus : std::uint8_t {
  kOk = 0,
  kFirstFrame,         // no previous frame yet: features detected, nothing estimated
  kNotInitialized,
  kInvalidParams,      // init only
  kBadImage,           // empty, not CV_8UC1, or not the camera's size (state untouched)
  kBadTime,            // t_ns <= previous t_ns (state untouched)
  kTooFewFeatures,     // fewer than min_features correspondences (e.g. a uniform image)
  kHomographyFailed,   // RANSAC found no plane / too small an inlier share
  kEssentialFailed,    // 5-point RANSAC failed and require_essential is set
  kAllMoving,          // more than max_moving_fraction of the features labelled moving
  kSegmentationFailed, // the motion classifier refused the input
  kNonFinite,          // a non-finite value appeared in an estimate
};

const char* to_string(FrontendStatus s);

struct FrontendParams {
  FeatureTrackerParams features{};  // width/height are taken from the camera model
  // RANSAC for H_{k-1}^k; the threshold is set from homography_threshold_px.
  RansacParams homography{};
  double homography_threshold_px = 1.5;
  // RANSAC for E_{k-1}^k (Sampson distance); threshold from essential_threshold_px.
  bool use_essential = true;
  bool require_essential = true;    // E failing -> kEssentialFailed (no estimate)
  RansacParams essential{};
  double essential_threshold_px = 1.0;
  // Classifier (mode: the paper's two tests or plane+parallax). eta1/eta2/noise_sigma are set
  // from the pixel values below.
  MotionSegParams seg{};
  // The paper's eta1 (homography transfer threshold) and the parallax test's per-point noise
  // follow the residual noise of the frame's static features: sigma_r, the per-axis transfer
  // residual of the homography's inliers (their median transfer error / 1.1774, the Rayleigh
  // median), smoothed over frames. eta1 = max(eta1_min_px, eta1_sigmas sigma_r); noise =
  // max(noise_min_px, sigma_r / sqrt 2) (both images carry it). A clean render and a real
  // camera's compression noise then share one default.
  double eta1_sigmas = 3.7;         // ~ the 99.9 % point of the Rayleigh-distributed transfer error
  double eta1_min_px = 0.5;
  double noise_min_px = 0.2;
  double eta2_px = 1.0;             // epipolar (Sampson) threshold (paper's eta2), pixels
  // Measurements: clusters of moving features.
  double cluster_radius_px = 30.0;  // link distance between moving features
  // ... and up to this distance when their compensated flows differ by less than
  // cluster_flow_tol_px per frame (clustering.h; cluster_far_px <= cluster_radius_px: off)
  double cluster_far_px = 60.0;
  double cluster_flow_tol_px = 0.7;
  // 0: a measurement is its features' centroid (the paper); 1: the midpoint of their extent
  // (clustering.h, ClusterParams::box_weight)
  double cluster_box_weight = 1.0;
  int min_cluster_size = 3;
  // Degeneracy limits.
  int min_features = 12;            // correspondences needed to estimate anything
  double min_inlier_fraction = 0.25;  // homography inliers / correspondences
  double max_moving_fraction = 0.6;   // more moving than this -> kAllMoving
  // Camera -> body rotation (default: camera looking forward, x right, y down: camera x = body
  // y, camera y = body z, camera z = body x). With an attitude pair it seeds LK and the
  // classifier with the rotation; without one, the mount's nominal "down" is the classifier's
  // coarse plane-normal prior (frontend.cpp).
  Eigen::Quaternionf q_body_cam = Eigen::Quaternionf(Eigen::Matrix3f((Eigen::Matrix3f() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished()));
  std::int64_t (*now_ns)() = nullptr;  // optional profiling clock (app-provided)
};

// The YAML keys of section `frontend` (rtos_shim/containers/param_table.h).
inline constexpr const char* kMotionSegModeNames[] = {"paper", "parallax", nullptr};

inline constexpr rt::ParamDef kFrontendParamTable[] = {
    rt::param<FrontendParams>("features", [](FrontendParams& p) -> auto& { return p.features.target_features; }, 16, kMaxFeatures, "",
        "KLT features kept alive"),
    rt::param<FrontendParams>("grid_cols", [](FrontendParams& p) -> auto& { return p.features.grid_cols; }, 1, 64, "",
        "replenish grid columns (each cell gets an even share)"),
    rt::param<FrontendParams>("grid_rows", [](FrontendParams& p) -> auto& { return p.features.grid_rows; }, 1, 64, "",
        "replenish grid rows"),
    rt::param<FrontendParams>("lk_window", [](FrontendParams& p) -> auto& { return p.features.lk_window; }, 5, 31, "px",
        "Lucas-Kanade window side, odd"),
    rt::param<FrontendParams>("pyramid_levels", [](FrontendParams& p) -> auto& { return p.features.pyramid_levels; }, 1, 6, "",
        "pyramid levels including full resolution"),
    rt::param<FrontendParams>("fb_threshold_px", [](FrontendParams& p) -> auto& { return p.features.fb_threshold_px; }, 0.05, 10, "px",
        "forward-backward error limit"),
    rt::param<FrontendParams>("fb_gate_px", [](FrontendParams& p) -> auto& { return p.features.fb_gate_px; }, 0, 10, "px",
        "forward-backward check in full only where a track disagrees with its neighbours' median flow by more than this (others on the finest level); 0: always full"),
    rt::param<FrontendParams>("refresh_cells", [](FrontendParams& p) -> auto& { return p.features.refresh_cells; }, 0, kMaxGridCells, "",
        "empty grid cells searched per frame once the feature target is reached; 0: off"),
    rt::choice<FrontendParams>("classifier", [](FrontendParams& p) -> auto& { return p.seg.mode; }, kMotionSegModeNames,
        "paper (homography and epipolar tests) | parallax (plane + parallax: keeps targets moving along epipolar lines)"),
    rt::param<FrontendParams>("eta1_sigmas", [](FrontendParams& p) -> auto& { return p.eta1_sigmas; }, 1, 20, "",
        "the paper's eta1 (homography transfer threshold) = max(eta1_min_px, this x sigma_r), sigma_r the frame's residual noise of the homography's inliers"),
    rt::param<FrontendParams>("eta1_min_px", [](FrontendParams& p) -> auto& { return p.eta1_min_px; }, 0.05, 20, "px",
        "floor of eta1"),
    rt::param<FrontendParams>("eta2_px", [](FrontendParams& p) -> auto& { return p.eta2_px; }, 0.1, 50, "px",
        "the paper's eta2 (epipolar Sampson threshold)"),
    rt::param<FrontendParams>("noise_min_px", [](FrontendParams& p) -> auto& { return p.noise_min_px; }, 0.01, 10, "px",
        "floor of the parallax test's per-point noise (sigma_r / sqrt 2)"),
    rt::param<FrontendParams>("homography_threshold_px", [](FrontendParams& p) -> auto& { return p.homography_threshold_px; }, 0.1, 50, "px",
        "RANSAC inlier threshold of the frame homography"),
    rt::param<FrontendParams>("max_structure_height_m", [](FrontendParams& p) -> auto& { return p.seg.max_structure_height_m; }, 0, 500, "m",
        "parallax: tallest static structure expected"),
    rt::param<FrontendParams>("cluster_radius_px", [](FrontendParams& p) -> auto& { return p.cluster_radius_px; }, 1, 500, "px",
        "link distance between moving features of one target"),
    rt::param<FrontendParams>("cluster_far_px", [](FrontendParams& p) -> auto& { return p.cluster_far_px; }, 0, 500, "px",
        "moving features up to this far apart join one target when their compensated flows agree within cluster_flow_tol_px; 0: off"),
    rt::param<FrontendParams>("cluster_flow_tol_px", [](FrontendParams& p) -> auto& { return p.cluster_flow_tol_px; }, 0.01, 50, "px",
        "... that agreement, per frame"),
    rt::param<FrontendParams>("cluster_box_weight", [](FrontendParams& p) -> auto& { return p.cluster_box_weight; }, 0, 1, "",
        "a measurement's position: 0 its features' centroid (the paper), 1 the midpoint of their extent"),
    rt::param<FrontendParams>("min_cluster_size", [](FrontendParams& p) -> auto& { return p.min_cluster_size; }, 1, 1000, "",
        "moving features a measurement needs"),
    rt::param<FrontendParams>("use_essential", [](FrontendParams& p) -> auto& { return p.use_essential; },
        "estimate the essential matrix (the paper's epipolar test; the parallax classifier's rotation)"),
};


// What the vehicle knows at frame k; every field has a validity flag (invalid or non-finite
// fields are ignored).
struct FrontendContext {
  Attitude attitude{};                       // q_nb at (about) t_k
  HeightSample height{};                     // camera height above ground
  Eigen::Vector3f velocity_ned_mps = Eigen::Vector3f::Zero();
  bool velocity_valid = false;
  // A later stage asks the feature tracker to keep features dense around this point
  // (normalized) from this frame on (the stationary check, around a target that stops).
  Eigen::Vector2f keep_density_at = Eigen::Vector2f::Zero();
  bool keep_density = false;
};

// The frame's tracked features with their labels (Frontend::process output).
using FeatureObsList = rt::StaticVector<FeatureObs, kMaxFeatures>;

struct FrontendTimings {
  std::int64_t track_ns = 0, undistort_ns = 0, homography_ns = 0, essential_ns = 0, classify_ns = 0,
               measure_ns = 0, total_ns = 0;
};

struct DebugFeature {
  std::uint32_t id = 0;
  Eigen::Vector2f prev_px = Eigen::Vector2f::Zero(), cur_px = Eigen::Vector2f::Zero();
  MotionLabel label = MotionLabel::kUnknown;
  std::int16_t cluster = -1;  // index into the scan, -1: none
};

struct FrontendDebug {
  rt::StaticVector<DebugFeature, kMaxFeatures> features;
  std::size_t n_inliers_h = 0, n_inliers_e = 0, n_moving = 0;
  double residual_px = 0, eta1_px = 0, noise_px = 0;  // the adaptive thresholds of this frame
  GeometryStatus h_status = GeometryStatus::kNoConsensus, e_status = GeometryStatus::kNoConsensus;
  MotionSegStatus seg_status = MotionSegStatus::kOk;
  FeatureFrameStats tracker{};
};

class Frontend {
 public:
  Frontend() = default;
  Frontend(const Frontend&) = delete;
  Frontend& operator=(const Frontend&) = delete;

  FrontendStatus init(const FrontendParams& p, const CameraModel& cam);
  // features_out (optional): the frame's tracked features with their labels.
  FrontendStatus process(const cv::Mat& grey, std::int64_t t_ns, const FrontendContext& ctx, FrameMotion& motion_out,
                         MeasurementScan& scan_out, FrontendDebug* debug = nullptr,
                         FeatureObsList* features_out = nullptr);
  void reset();  // forget the previous frame (e.g. after a camera gap)

  const FeatureTracker& tracker() const { return tracker_; }
  const FrontendTimings& timings() const { return timings_; }
  const HomographyResult& homography() const { return hres_; }
  const EssentialResult& essential() const { return eres_; }
  const FrontendParams& params() const { return p_; }
  // Labels of the last frame's correspondences (same order as correspondence_index()).
  std::size_t correspondences() const { return nc_; }
  MotionLabel label(std::size_t i) const { return labels_[i]; }
  std::size_t correspondence_index(std::size_t i) const { return idx_[i]; }  // into tracker()
  const Eigen::Vector2d& correspondence_pos(std::size_t i) const { return cur_n_[i]; }  // normalized, frame k

 private:
  std::int64_t now() const { return p_.now_ns ? p_.now_ns() : 0; }
  FrontendStatus process_frame(const cv::Mat& grey, std::int64_t t_ns, const FrontendContext& ctx,
                               FrameMotion& motion_out, MeasurementScan& scan_out, FrontendDebug* debug);
  FrontendStatus finish(FrontendStatus s, FrameMotion& m, MeasurementScan& scan, FrontendDebug* dbg, std::int64_t t0);
  bool attitude_rotation(const Attitude& a, Eigen::Matrix3d& R_prev_to_cur) const;
  void update_thresholds(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur, FrontendDebug* debug);

  FrontendParams p_{};
  CameraModel cam_{};
  bool initialized_ = false;
  FeatureTracker tracker_;
  FeatureClusterer clusterer_;
  bool have_prev_ = false;
  std::int64_t t_prev_ns_ = 0;
  Attitude att_prev_{};
  Eigen::Vector3d n_hist_ = Eigen::Vector3d::UnitZ();  // last plane normal (previous camera frame)
  int n_hist_age_ = -1;                                 // frames since it was estimated; -1: none
  Eigen::Matrix3d K_ = Eigen::Matrix3d::Identity(), Kinv_ = Eigen::Matrix3d::Identity();

  std::size_t nc_ = 0;
  std::array<Eigen::Vector2d, kMaxFeatures> prev_n_{}, cur_n_{};
  std::array<std::uint16_t, kMaxFeatures> idx_{};
  std::array<MotionLabel, kMaxFeatures> labels_{};
  std::array<ClusterInput, kMaxFeatures> moving_{};
  std::array<std::uint16_t, kMaxFeatures> moving_idx_{};
  HomographyResult hres_{};
  std::array<double, kMaxFeatures> resid_{};  // transfer errors of H's inliers (scratch)
  double sigma_r_ = -1;                        // smoothed residual sigma, normalized; < 0: none yet
  EssentialResult eres_{};
  FrontendTimings timings_{};
};

}  // namespace kestrel::algo
