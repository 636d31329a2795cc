// Moving / non-moving classification: see motion_seg.h.
#include "algo/motion_seg/motion_seg.h"

#include <cmath>

#include <Eigen/SVD>

namespace kestrel::algo {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

bool finite2(const Eigen::Vector2d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

bool params_ok(const MotionSegParams& p) {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  return pos(p.eta1) && pos(p.eta2) && pos(p.noise_sigma) && std::isfinite(p.parallax_sigmas) &&
         p.parallax_sigmas >= 0 && pos(p.max_structure_height_m) && std::isfinite(p.ground_tolerance_m) &&
         p.ground_tolerance_m >= 0 && pos(p.max_height_ratio) && p.max_height_ratio < 1.0 &&
         std::isfinite(p.default_ground_ratio) && p.default_ground_ratio >= 0 && std::isfinite(p.min_translation) &&
         std::isfinite(p.min_parallax_baseline);
}

// gamma of a static point with height ratio rho = z / d on the ray with n^T x = nx.
double gamma_of_rho(double rho, double nx) { return rho * nx / (1.0 - rho); }

struct PlaneGeometry {
  Eigen::Matrix3d Hs;  // Euclidean-scaled homography R + t~ n^T
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t;   // t~ = t / d
  Eigen::Vector3d n;   // unit ground normal, previous camera frame
  ParallaxSource source = ParallaxSource::kNone;
};

// Scales H to the Euclidean homography: middle singular value 1, sign such that the third
// coordinate of Hs x is positive for the inliers (depth ratio of ground points > 0).
bool euclidean_scale(const Eigen::Matrix3d& H, std::span<const Eigen::Vector2d> prev, const std::uint8_t* inl,
                     Eigen::Matrix3d& Hs) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H);
  const double s2 = svd.singularValues()(1);
  if (!(s2 > 1e-12) || !std::isfinite(s2)) return false;
  Hs = H / s2;
  double w = 0;
  for (std::size_t i = 0; i < prev.size(); ++i)
    if (inl[i]) w += Hs(2, 0) * prev[i].x() + Hs(2, 1) * prev[i].y() + Hs(2, 2);
  if (w < 0) Hs = -Hs;
  return Hs.allFinite();
}

// Picks the sign of (t~, n) so that the ground lies in front: mean n^T x > 0 over the inliers.
void orient(PlaneGeometry& g, std::span<const Eigen::Vector2d> prev, const std::uint8_t* inl) {
  double s = 0;
  for (std::size_t i = 0; i < prev.size(); ++i)
    if (inl[i]) s += g.n.x() * prev[i].x() + g.n.y() * prev[i].y() + g.n.z();
  if (s < 0) {
    g.n = -g.n;
    g.t = -g.t;
  }
}

bool geometry_from_essential(const EssentialResult& e, std::span<const Eigen::Vector2d> prev,
                             const HomographyResult& h, PlaneGeometry& g) {
  if (e.status != GeometryStatus::kOk || !e.pose_valid || !e.R.allFinite() || !e.t.allFinite()) return false;
  // Hs - R = t~ n^T; the direction of t~ is E's t (its sign does not matter: orient() fixes it).
  const Eigen::Matrix3d M = g.Hs - e.R;
  const Eigen::Vector3d th = e.t.normalized();
  const Eigen::Vector3d m = M.transpose() * th;  // = (t~ . th) n
  const double mn = m.norm();
  if (!(mn > 1e-12) || !std::isfinite(mn)) return false;
  g.n = m / mn;
  g.t = M * g.n;
  g.R = e.R;
  g.source = ParallaxSource::kEssential;
  orient(g, prev, h.inlier.data());
  return g.t.allFinite() && g.n.allFinite();
}

// Ground normal from the attitude: on the plane n^T X = d, Hs m = R m for every m orthogonal
// to n, so R follows from Hs on that plane and t~ = (Hs - R) n. No essential matrix needed.
bool geometry_from_normal(const Eigen::Vector3d& n_prior, std::span<const Eigen::Vector2d> prev,
                          const HomographyResult& h, PlaneGeometry& g) {
  const Eigen::Vector3d n = n_prior.normalized();
  const Eigen::Vector3d m1 = n.unitOrthogonal();
  const Eigen::Vector3d m2 = n.cross(m1);
  const Eigen::Vector3d a = g.Hs * m1, b = g.Hs * m2;
  Eigen::Matrix3d A, B;
  A << a, b, a.cross(b).normalized();
  B << m1, m2, n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A * B.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) return false;
  g.n = n;
  g.t = (g.Hs - R) * n;
  g.R = R;
  g.source = ParallaxSource::kNormalPrior;
  orient(g, prev, h.inlier.data());
  return g.t.allFinite();
}

// The other solution of Hs = R + t n^T (a plane-induced homography has two physical ones).
// With u = R^T t and b = u + |t|^2 n / 2, Hs^T Hs - I = n b^T + b n^T, which the twin
// factorizes with the roles swapped: n' = b / |b|, u' = |b| n - |t|^2 n' / 2 (|t'| = |t|),
// R' = Hs (I + u' n'^T)^-1 (projected onto SO(3): Hs is noisy), t' = R' u'. Verified exact
// on noise-free homographies; the sign of (t', n') is fixed by orient().
bool twin_geometry(const PlaneGeometry& g, std::span<const Eigen::Vector2d> prev, const HomographyResult& h,
                   PlaneGeometry& out) {
  const Eigen::Vector3d u = g.R.transpose() * g.t;
  const double tt = g.t.squaredNorm();
  const Eigen::Vector3d b = u + 0.5 * tt * g.n;
  const double bn = b.norm();
  if (!(bn > 1e-12) || !(tt > 1e-18)) return false;
  const Eigen::Vector3d n2 = b / bn;
  const Eigen::Vector3d u2 = bn * g.n - 0.5 * tt * n2;
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() + u2 * n2.transpose();
  const double det = A.determinant();
  if (!(std::fabs(det) > 1e-9)) return false;
  const Eigen::Matrix3d R2 = g.Hs * A.inverse();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R2, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (!(R.determinant() > 0)) return false;
  // Re-fit t' n'^T to Hs - R (rank one), as from E.
  const Eigen::Matrix3d M = g.Hs - R;
  const Eigen::Vector3d m = M.transpose() * (R * u2).normalized();
  const double mn = m.norm();
  if (!(mn > 1e-12) || !std::isfinite(mn)) return false;
  out = g;
  out.R = R;
  out.n = m / mn;
  out.t = M * out.n;
  orient(out, prev, h.inlier.data());
  return out.t.allFinite() && out.n.allFinite();
}

bool geometry_from_context(const MotionContext& c, std::span<const Eigen::Vector2d> prev, const HomographyResult& h,
                           PlaneGeometry& g) {
  if (!c.velocity_valid || !c.height_valid || !c.normal_valid || !(c.dt_s > 0) || !(c.height_m > 0) ||
      !c.velocity_cam_mps.allFinite() || !c.ground_normal_cam.allFinite() || !(c.ground_normal_cam.norm() > 0.5))
    return false;
  const Eigen::Matrix3d R = c.rotation_valid && c.R_prior.allFinite() ? c.R_prior : Eigen::Matrix3d::Identity();
  // X_cur = R (X_prev - v dt)  ->  t = -R v dt, t~ = t / h.
  g.t = -(R * c.velocity_cam_mps) * (c.dt_s / c.height_m);
  g.n = c.ground_normal_cam.normalized();
  g.R = R;
  g.source = ParallaxSource::kContext;
  orient(g, prev, h.inlier.data());
  return true;
}

}  // namespace

MotionSegStatus classify_motion(std::span<const Eigen::Vector2d> prev, std::span<const Eigen::Vector2d> cur,
                                const HomographyResult& h, const EssentialResult* e, const MotionSegParams& p,
                                const MotionContext& ctx, std::span<MotionLabel> labels, MotionSegStats* stats,
                                std::span<ParallaxMeasurement> parallax) {
  if (stats) *stats = MotionSegStats{};
  const std::size_t n = prev.size();
  if (cur.size() != n || labels.size() != n || n > kMaxCorrespondences ||
      (!parallax.empty() && parallax.size() != n))
    return MotionSegStatus::kSizeMismatch;
  for (auto& l : labels) l = MotionLabel::kUnknown;
  for (auto& m : parallax) m = ParallaxMeasurement{};
  if (!params_ok(p)) {
    if (stats) stats->n_unknown = n;
    return MotionSegStatus::kInvalidParams;
  }
  if (h.status != GeometryStatus::kOk || !h.H.allFinite() || h.num_points != n) {
    if (stats) stats->n_unknown = n;
    return MotionSegStatus::kNoHomography;
  }
  MotionSegStatus status = MotionSegStatus::kOk;
  const bool have_e = e && e->status == GeometryStatus::kOk && e->E.allFinite() && e->num_points == n;

  PlaneGeometry g;
  bool have_geometry = false;
  double rho_lo = -p.default_ground_ratio, rho_hi = p.max_height_ratio;
  if (p.mode == MotionSegMode::kPlaneParallax && euclidean_scale(h.H, prev, h.inlier.data(), g.Hs)) {
    const bool have_normal = ctx.normal_valid && ctx.ground_normal_cam.allFinite() && ctx.ground_normal_cam.norm() > 0.5;
    // 1. E + H, accepted if its plane normal agrees with the attitude (when known): a nearly
    //    planar scene leaves E with the two-fold homography ambiguity, the wrong twin has a
    //    different normal. 2. Full metric context (with gyro rotation). 3. H + attitude
    //    normal. 4. Velocity + height + normal without rotation (R = I).
    if (have_e && geometry_from_essential(*e, prev, h, g)) {
      if (!have_normal) {
        have_geometry = true;
      } else {
        // E's solution or its homography twin, whichever normal is closer to the prior; an
        // accurate (attitude) normal must also agree within max_normal_disagreement_rad, a
        // coarse one only chooses.
        const Eigen::Vector3d np = ctx.ground_normal_cam.normalized();
        PlaneGeometry tw;
        if (twin_geometry(g, prev, h, tw) && tw.n.dot(np) > g.n.dot(np)) g = tw;
        have_geometry = ctx.normal_coarse || g.n.dot(np) >= std::cos(p.max_normal_disagreement_rad);
      }
    }
    const bool accurate_normal = have_normal && !ctx.normal_coarse;
    // A full metric context (gyro rotation, velocity, height, normal) beats H + normal.
    if (!have_geometry && ctx.rotation_valid) have_geometry = geometry_from_context(ctx, prev, h, g);
    if (!have_geometry && accurate_normal) have_geometry = geometry_from_normal(ctx.ground_normal_cam, prev, h, g);
    if (!have_geometry) have_geometry = geometry_from_context(ctx, prev, h, g);
    if (have_geometry && !(g.t.norm() >= p.min_translation)) {
      have_geometry = false;
      status = MotionSegStatus::kNoTranslation;
    }
    if (ctx.height_valid && ctx.height_m > 0 && std::isfinite(ctx.height_m)) {
      rho_lo = -p.ground_tolerance_m / ctx.height_m;
      rho_hi = std::fmin(p.max_structure_height_m / ctx.height_m, p.max_height_ratio);
    }
  }
  if (p.mode == MotionSegMode::kPaperTwoTest && !have_e) status = MotionSegStatus::kNoEpipolar;
  if (p.mode == MotionSegMode::kPlaneParallax && !have_geometry && status == MotionSegStatus::kOk)
    status = MotionSegStatus::kNoEpipolar;
  if (stats) {
    stats->source = have_geometry ? g.source : ParallaxSource::kNone;
    if (have_geometry) {
      stats->t_over_d = g.t;
      stats->normal = g.n;
    }
    stats->height_ratio_max = rho_hi;
  }

  const double k_sigma = p.parallax_sigmas;
  // Plane + parallax measurement of correspondence i; returns true if it is not static.
  auto measure = [&](std::size_t i, ParallaxMeasurement& pm) -> bool {
      // Plane + parallax: cur ~ Hs x + gamma t~  ->  r = cur q3 - q12 = gamma u, u = t~12 - cur t~3.
      const Eigen::Vector3d x(prev[i].x(), prev[i].y(), 1.0);
      const Eigen::Vector3d q = g.Hs * x;
      const Eigen::Vector2d r = cur[i] * q.z() - q.head<2>();
      const Eigen::Vector2d u = g.t.head<2>() - cur[i] * g.t.z();
      const double uu = u.squaredNorm();
      const double nx = g.n.dot(x);
      bool moving = false;
      if (!(q.z() > 0)) {
        moving = true;  // ground ray maps behind the current camera: not static
      } else if (!(std::sqrt(uu) >= p.min_parallax_baseline * q.z())) {
        // At the epipole: parallax direction undefined; off-line distance is |r| / q3.
        pm.epipolar_dist = r.norm() / q.z();
        moving = pm.epipolar_dist > kSqrt2 * p.eta2;
      } else {
        pm.gamma = r.dot(u) / uu;
        const Eigen::Vector2d perp = r - pm.gamma * u;
        pm.epipolar_dist = perp.norm() / q.z();
        // Both images carry noise sigma; through Hs the previous point's noise scales by ~1/q3.
        pm.gamma_sigma = std::sqrt(2.0) * p.noise_sigma * q.z() / std::sqrt(uu);
        pm.rho = (nx + pm.gamma) != 0 ? pm.gamma / (nx + pm.gamma) : -1e9;
        pm.valid = true;
        pm.epipolar_sigmas = pm.epipolar_dist / (kSqrt2 * p.noise_sigma);
        const double margin = k_sigma * pm.gamma_sigma;
        double g_lo = 0, g_hi = 0;
        if (nx > 1e-6) {
          g_lo = gamma_of_rho(rho_lo, nx);
          g_hi = gamma_of_rho(rho_hi, nx);
          pm.lo_sigmas = (pm.gamma - g_lo) / pm.gamma_sigma;
          pm.hi_sigmas = (pm.gamma - g_hi) / pm.gamma_sigma;
          pm.bounded = std::isfinite(pm.lo_sigmas) && std::isfinite(pm.hi_sigmas);
          pm.excess_sigmas = pm.gamma < g_lo   ? pm.lo_sigmas
                             : pm.gamma > g_hi ? pm.hi_sigmas
                                               : 0.0;
        }
        if (pm.epipolar_dist > kSqrt2 * p.eta2) {
          moving = true;  // the paper's epipolar test (perpendicular distance = sqrt 2 x Sampson)
        } else if (q.z() + pm.gamma * g.t.z() <= 0) {
          moving = true;  // would be behind the current camera
        } else if (nx > 1e-6) {
          moving = pm.gamma < g_lo - margin || pm.gamma > g_hi + margin;
        }
        // nx <= 0 (ray at or above the horizon): no height bound; the epipolar test decides.
      }
      return moving;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite2(prev[i]) || !finite2(cur[i])) {
      labels[i] = MotionLabel::kUnknown;
      continue;
    }
    const double eh = homography_transfer_error(h.H, prev[i], cur[i]);
    if (eh <= p.eta1) {
      labels[i] = MotionLabel::kStatic;
      if (have_geometry && !parallax.empty()) measure(i, parallax[i]);  // diagnostics only
      continue;
    }
    if (p.mode == MotionSegMode::kPaperTwoTest) {
      if (!have_e) {
        labels[i] = MotionLabel::kMoving;
      } else {
        labels[i] = sampson_distance(e->E, prev[i], cur[i]) > p.eta2 ? MotionLabel::kMoving : MotionLabel::kParallax;
      }
      continue;
    }
    if (!have_geometry) {
      labels[i] = MotionLabel::kMoving;  // no resolvable parallax: the first test alone
      continue;
    }
    ParallaxMeasurement pm;
    const bool moving = measure(i, pm);
    if (!parallax.empty()) parallax[i] = pm;
    labels[i] = moving ? MotionLabel::kMoving : MotionLabel::kParallax;
  }
  if (stats)
    for (const auto l : labels) {
      switch (l) {
        case MotionLabel::kStatic: ++stats->n_static; break;
        case MotionLabel::kParallax: ++stats->n_parallax; break;
        case MotionLabel::kMoving: ++stats->n_moving; break;
        case MotionLabel::kUnknown: ++stats->n_unknown; break;
      }
    }
  return status;
}

}  // namespace kestrel::algo
