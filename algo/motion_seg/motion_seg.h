// Moving / non-moving classification of frame-to-frame feature correspondences.
//
// Two selectable rules:
//  * kPaperTwoTest: the paper's rule. M_out = homography outliers (|cur - pi(H prev)| > eta1),
//    M_moving = {M_out : Sampson distance w.r.t. E > eta2} (the Sampson version of
//    |eps_k^T E eps_{k-1}| > eta2). Blind to targets moving along the epipolar lines, e.g. a
//    car followed by the drone (issue 9).
//  * kPlaneParallax (default, issue 9): plane + parallax. With H scaled to the Euclidean
//    homography R + t~ n^T (t~ = t / d, d = camera height over the ground plane, n = plane
//    normal in the previous camera frame), a STATIC point satisfies cur ~ H prev + gamma t~
//    with gamma = z / Z (z its height above the plane, Z its depth), i.e. its implied height
//    ratio rho = z / d = gamma / (n^T prev + gamma) lies in [-ground_tolerance_m / d,
//    max_structure_height_m / d] (and below 1: nothing visible below the horizon is higher
//    than the camera). A correspondence is moving if it is off its epipolar line (the
//    paper's test) OR its gamma is outside that static interval by more than
//    parallax_sigmas of its own noise-propagated uncertainty OR its point would be behind a
//    camera. A target moving WITH the camera (following) gets rho < 0 ("below the ground");
//    one moving against it at speed ratio a gets rho = a / (1 + a), detectable when that
//    exceeds max_structure_height_m / d (a fundamental two- and multi-view ambiguity: such a
//    target is indistinguishable from a static point at that height).
//    R, t~ and n come, in this order of preference, from (1) the essential matrix (R, t
//    direction) and the homography scaled to its Euclidean form (middle singular value 1):
//    Hs - R = t~ n^T; a nearly planar scene leaves E with the homography's two-fold ambiguity,
//    so when a "down" prior is known (attitude, or a coarse prior: previous frames / the
//    mount) the one of {this solution, its exact homography twin} whose n is closer to the
//    prior is taken, if within the tolerance (on real footage E alone sometimes picks the
//    wrong twin, and the followed car then looks like static parallax); (2) Hs and the
//    context's velocity, dt, height, normal and gyro rotation (t~ = -R v dt / h) when all are
//    valid; (3) Hs and the attitude's ground normal alone (Hs m = R m for m orthogonal to n,
//    t~ = (Hs - R) n); (4) the context without rotation (R = I). The height sets the
//    structure bound; without it only rho < max_height_ratio is used.
// Allocation-free, O(N); labels are written to a caller span. Capacity: kMaxCorrespondences.
#pragma once
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "algo/geometry/essential.h"
#include "algo/geometry/homography.h"

namespace kestrel::algo {

enum class MotionLabel : std::uint8_t {
  kStatic = 0,    // explained by the ground-plane homography
  kParallax = 1,  // homography outlier explained as static off-plane structure
  kMoving = 2,    // neither: a candidate target feature
  kUnknown = 3,   // not classifiable (no valid H, non-finite input)
};

enum class MotionSegMode : std::uint8_t { kPaperTwoTest, kPlaneParallax };

enum class MotionSegStatus : std::uint8_t {
  kOk = 0,
  kNoHomography,     // H not kOk: every label kUnknown
  kSizeMismatch,     // prev / cur / labels of different sizes, or > kMaxCorrespondences
  kInvalidParams,
  kNoTranslation,    // ok, but |t~| too small to resolve parallax: outliers beyond eta1 moving
  kNoEpipolar,       // ok, but no E and no usable context: paper's first test only
};

struct MotionSegParams {
  MotionSegMode mode = MotionSegMode::kPlaneParallax;
  double eta1 = 2.0e-3;      // homography transfer threshold, normalized units (~1 px at f=500)
  // Epipolar threshold, normalized units: the Sampson distance w.r.t. E in kPaperTwoTest; in
  // kPlaneParallax the perpendicular distance to the epipolar line through pi(H prev) and the
  // epipole, compared with sqrt(2) eta2 (its Sampson equivalent when both images are noisy).
  double eta2 = 2.0e-3;
  // Plane + parallax (kPlaneParallax only):
  double noise_sigma = 1.0e-3;        // per-image point noise, normalized units (0.5 px at f=500)
  double parallax_sigmas = 3.0;       // margin on gamma, in sigmas of its propagated noise
  double max_structure_height_m = 15.0;  // tallest static structure expected
  double ground_tolerance_m = 0.5;    // how far below the plane a static point may be
  double max_height_ratio = 0.95;     // rho bound when the height is unknown or low (z < d)
  double default_ground_ratio = 0.05; // -rho lower bound when the height is unknown
  double min_translation = 2.0e-3;    // |t~| below which parallax is unresolvable
  double max_normal_disagreement_rad = 0.1;  // E-derived plane normal (or its twin) vs attitude normal
  double min_parallax_baseline = 1.0e-3;  // |u| / q3 below which gamma is unresolved (near the epipole)
};

// What the vehicle knows about the frame pair. Every field has a validity flag.
struct MotionContext {
  double height_m = 0.0;  // camera height above the ground plane (rangefinder)
  bool height_valid = false;
  Eigen::Vector3d velocity_cam_mps = Eigen::Vector3d::Zero();  // camera velocity, PREVIOUS camera frame
  double dt_s = 0.0;
  bool velocity_valid = false;  // needs dt_s > 0 and height_valid to give t~
  Eigen::Matrix3d R_prior = Eigen::Matrix3d::Identity();  // X_cur = R X_prev (gyro integration)
  bool rotation_valid = false;
  Eigen::Vector3d ground_normal_cam = Eigen::Vector3d(0, 0, 1);  // unit "down", PREVIOUS camera frame
  bool normal_valid = false;
  // The normal above is only a coarse prior (not from a measured attitude: the previous frames'
  // plane normal, or the mount's nominal "down" for a level vehicle). It then only chooses
  // between E's plane solution and its homography twin (the closer one is taken, whatever the
  // angle); it is never used on its own to build the geometry (geometry_from_normal needs an
  // accurate normal).
  bool normal_coarse = false;
};

enum class ParallaxSource : std::uint8_t { kNone, kEssential, kNormalPrior, kContext };

struct MotionSegStats {
  std::size_t n_static = 0, n_parallax = 0, n_moving = 0, n_unknown = 0;
  ParallaxSource source = ParallaxSource::kNone;
  Eigen::Vector3d t_over_d = Eigen::Vector3d::Zero();  // t~ used (previous->current, camera frame)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    // n used (previous camera frame)
  double height_ratio_max = 0.0;                       // rho upper bound used
};

// Per-correspondence parallax measurements (plane + parallax), for diagnostics: gamma, its
// 1-sigma, the implied height ratio rho, and the distance to the epipolar line.
// Filled for every correspondence when a plane geometry is available (also for kStatic ones).
struct ParallaxMeasurement {
  double gamma = 0.0, gamma_sigma = 0.0, rho = 0.0, epipolar_dist = 0.0;
  double excess_sigmas = 0.0;    // signed distance of gamma outside the static interval, in gamma_sigma
  // Unclipped signed distances of gamma to the interval's bounds, in gamma_sigma: a static point
  // has lo_sigmas >= 0 and hi_sigmas <= 0 (up to noise). Only meaningful when `bounded`.
  double lo_sigmas = 0.0, hi_sigmas = 0.0;
  bool bounded = false;          // the ray is below the horizon (n^T x > 0): the interval applies
  double epipolar_sigmas = 0.0;  // epipolar_dist in units of its noise (sqrt 2 noise_sigma)
  bool valid = false;
};

// Classifies prev[i] <-> cur[i] (normalized). `h` must be the result for the same spans;
// `e` may be null (or not kOk): then the context (or, failing that, the first test only) is
// used. labels.size() must equal prev.size(). stats and parallax may be null; parallax, if
// given, must have prev.size() entries.
MotionSegStatus classify_motion(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                const HomographyResult& h, const EssentialResult* e,
                                const MotionSegParams& params, const MotionContext& ctx,
                                std::span<MotionLabel> labels, MotionSegStats* stats = nullptr,
                                std::span<ParallaxMeasurement> parallax = {});

}  // namespace kestrel::algo
