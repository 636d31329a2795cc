#include "algo/mtt/ransac_init.h"

#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <cmath>

namespace kestrel::algo::mtt {

bool fit_trajectory(const double* tau_s, const Vec2* z, const Mat2* W, std::size_t n, Vec6& theta) {
  constexpr int dim = 4;
  if (n * 2 < static_cast<std::size_t>(dim)) return false;
  Mat6 N = Mat6::Zero();
  Vec6 b = Vec6::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Matrix<double, 2, 6> A = Eigen::Matrix<double, 2, 6>::Zero();
    const double t = tau_s[i];
    A(0, 0) = A(1, 1) = 1.0;
    A(0, 2) = A(1, 3) = t;
    const Eigen::Matrix<double, 6, 2> AtW = A.transpose() * W[i];
    N.noalias() += AtW * A;
    b.noalias() += AtW * z[i];
  }
  theta.setZero();
  const Eigen::Matrix4d N4 = N.topLeftCorner<4, 4>();
  Eigen::LDLT<Eigen::Matrix4d> ldlt(N4);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff())) return false;
  theta.head<4>() = ldlt.solve(b.head<4>());
  return theta.allFinite();
}

std::size_t RansacInitializer::score(const MeasurementWindow& window, const Vec6& theta, float thr,
                                     std::size_t to_beat, bool collect, Hypothesis* out) const {
  std::size_t s = 0;
  const std::size_t n_scans = window.size();
  if (collect) out->n_inliers = 0;
  for (std::size_t a = 0; a < n_scans; ++a) {
    // Even if every remaining scan held an inlier, this hypothesis could not beat the best.
    if (!collect && s + (n_scans - a) <= to_beat) return s;
    const WindowScan& sc = window.scan(a);
    if (sc.n_free == 0) continue;
    const double t = tau_[a];
    const auto px = static_cast<float>(theta(0) + theta(2) * t + 0.5 * theta(4) * t * t);
    const auto py = static_cast<float>(theta(1) + theta(3) * t + 0.5 * theta(5) * t * t);
    if (!collect) {
      int hit = 0;
      for (std::size_t j = 0; j < sc.n; ++j) {
        const float dx = sc.x[j] - px, dy = sc.y[j] - py;
        const float m2 = sc.ixx[j] * dx * dx + 2.0f * sc.ixy[j] * dx * dy + sc.iyy[j] * dy * dy;
        hit |= static_cast<int>(m2 <= thr) & static_cast<int>(sc.used[j] == 0);
      }
      s += static_cast<std::size_t>(hit);
    } else {
      float best = thr;
      int best_j = -1;
      for (std::size_t j = 0; j < sc.n; ++j) {
        if (sc.used[j]) continue;
        const float dx = sc.x[j] - px, dy = sc.y[j] - py;
        const float m2 = sc.ixx[j] * dx * dx + 2.0f * sc.ixy[j] * dx * dy + sc.iyy[j] * dy * dy;
        if (m2 <= best) {
          best = m2;
          best_j = static_cast<int>(j);
        }
      }
      if (best_j >= 0) {
        ++s;
        out->inliers[out->n_inliers++] = InlierRef{static_cast<std::uint8_t>(a), static_cast<std::uint8_t>(best_j)};
      }
    }
  }
  return s;
}

namespace {
// Draws uniformly one free measurement of `sc` within `reach` of z (reservoir sampling);
// -1 if none.
int draw_reachable(const WindowScan& sc, const Vec2& z, double reach, Pcg32& rng) {
  int pick = -1;
  std::uint32_t seen = 0;
  const double r2 = reach * reach;
  for (std::size_t j = 0; j < sc.n; ++j) {
    if (sc.used[j]) continue;
    const double dx = sc.x[j] - z.x(), dy = sc.y[j] - z.y();
    if (dx * dx + dy * dy > r2) continue;
    ++seen;
    if (rng.below(seen) == 0) pick = static_cast<int>(j);
  }
  return pick;
}
}  // namespace

bool RansacInitializer::find(const MeasurementWindow& window, const TrackerParams& params, Pcg32& rng,
                             Hypothesis& best, std::uint64_t& hypotheses_tried) {
  best.score = 0;
  best.n_inliers = 0;
  const std::size_t n_scans = window.size();
  if (n_scans < 2) return false;
  const WindowScan& cur = window.scan(0);
  std::size_t n_cur = 0;
  for (std::size_t j = 0; j < cur.n; ++j)
    if (!cur.used[j]) current_free_[n_cur++] = static_cast<std::uint8_t>(j);
  if (n_cur == 0) return false;
  std::size_t n_earlier = 0;
  for (std::size_t a = 0; a < n_scans; ++a) {
    tau_[a] = static_cast<double>(window.scan(a).t_ns - cur.t_ns) * 1e-9;
    if (a > 0 && window.scan(a).n_free > 0) earlier_[n_earlier++] = static_cast<std::uint8_t>(a);
  }
  if (n_earlier == 0) return false;

  const auto thr = static_cast<float>(params.init_gate * params.init_cov_scale);
  Vec6 best_theta = Vec6::Zero();
  std::size_t best_score = 0;
  for (std::size_t it = 0; it < params.ransac_iterations; ++it) {
    // Minimal subset: a current measurement plus one from an earlier scan.
    const std::size_t i = current_free_[rng.below(static_cast<std::uint32_t>(n_cur))];
    double taus[2];
    Vec2 zs[2];
    Mat2 Ws[2];
    taus[0] = 0.0;
    zs[0] = cur.pos(i);
    Ws[0] = cur.cov(i).inverse();
    const double base_reach = 3.0 * std::sqrt(static_cast<double>(cur.cxx[i] + cur.cyy[i]));
    const std::size_t a = earlier_[rng.below(static_cast<std::uint32_t>(n_earlier))];
    const WindowScan& sc = window.scan(a);
    const double reach = params.max_speed * std::abs(tau_[a]) + 2.0 * base_reach;
    const int j = draw_reachable(sc, zs[0], reach, rng);
    ++hypotheses_tried;
    if (j < 0) continue;
    taus[1] = tau_[a];
    zs[1] = sc.pos(static_cast<std::size_t>(j));
    Ws[1] = sc.cov(static_cast<std::size_t>(j)).inverse();
    Vec6 theta;
    if (!fit_trajectory(taus, zs, Ws, 2, theta)) continue;
    if (theta.segment<2>(2).norm() > params.max_speed) continue;
    const std::size_t s = score(window, theta, thr, best_score, false, nullptr);
    if (s > best_score) {
      best_score = s;
      best_theta = theta;
      if (best_score >= params.early_stop_score) break;
    }
  }
  if (best_score < params.min_init_score) return false;

  // Local optimization: refit on every inlier of the best hypothesis, keep it if not worse.
  Hypothesis h;
  (void)score(window, best_theta, thr, 0, true, &h);
  h.theta = best_theta;
  h.score = h.n_inliers;
  {
    double taus[kMaxWindowScans];
    Vec2 zs[kMaxWindowScans];
    Mat2 Ws[kMaxWindowScans];
    for (std::size_t k = 0; k < h.n_inliers; ++k) {
      const WindowScan& sc = window.scan(h.inliers[k].age);
      taus[k] = tau_[h.inliers[k].age];
      zs[k] = sc.pos(h.inliers[k].index);
      Ws[k] = sc.cov(h.inliers[k].index).inverse();
    }
    Vec6 refit;
    if (fit_trajectory(taus, zs, Ws, h.n_inliers, refit) && refit.segment<2>(2).norm() <= params.max_speed) {
      Hypothesis h2;
      (void)score(window, refit, thr, 0, true, &h2);
      // The refit must still explain a current measurement (age 0).
      if (h2.n_inliers >= h.n_inliers && h2.n_inliers > 0 && h2.inliers[0].age == 0) {
        h2.theta = refit;
        h2.score = h2.n_inliers;
        h = h2;
      }
    }
  }
  if (h.score < params.min_init_score || h.n_inliers == 0 || h.inliers[0].age != 0) return false;
  // Consensus check: the WLS fit of the final inliers must explain them as one trajectory
  // (chi-square per degree of freedom); a hypothesis stitched from two targets fails here.
  {
    double taus[kMaxWindowScans];
    Vec2 zs[kMaxWindowScans];
    Mat2 Ws[kMaxWindowScans];
    for (std::size_t k = 0; k < h.n_inliers; ++k) {
      const WindowScan& sc = window.scan(h.inliers[k].age);
      taus[k] = tau_[h.inliers[k].age];
      zs[k] = sc.pos(h.inliers[k].index);
      Ws[k] = sc.cov(h.inliers[k].index).inverse();
    }
    Vec6 fit;
    constexpr int dim = 4;  // p and v
    if (!fit_trajectory(taus, zs, Ws, h.n_inliers, fit)) return false;
    double chi2 = 0.0;
    for (std::size_t k = 0; k < h.n_inliers; ++k) {
      const double t = taus[k];
      const Vec2 r = zs[k] - (fit.segment<2>(0) + fit.segment<2>(2) * t);
      chi2 += r.dot(Ws[k] * r);
    }
    const double dof = static_cast<double>(2 * h.n_inliers) - dim;
    if (dof > 0.0 && chi2 / dof > params.init_max_chi2_per_dof) return false;
    h.theta = fit;
  }
  best = h;
  return true;
}

}  // namespace kestrel::algo::mtt
