// Homography RANSAC: see homography.h.
#include "algo/geometry/homography.h"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace kestrel::algo {
namespace {

using Vec2 = Eigen::Vector2d;
using Mat3 = Eigen::Matrix3d;

bool finite2(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

double cross2(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Hartley normalization of a point set given by index or pointer: centroid to 0, mean
// distance sqrt(2). T maps original -> normalized. false if all points coincide.
struct Norm {
  double cx = 0, cy = 0, s = 1;
  Mat3 T() const {
    Mat3 t;
    t << s, 0, -s * cx, 0, s, -s * cy, 0, 0, 1;
    return t;
  }
  Mat3 Tinv() const {
    Mat3 t;
    t << 1 / s, 0, cx, 0, 1 / s, cy, 0, 0, 1;
    return t;
  }
};

// Degenerate 4-sample: a collinear (or coincident) triple in either image, or an orientation
// flip between the images (a plane homography of points in front of both cameras preserves
// the orientation of every triple).
bool sample_ok(const Vec2* p, const Vec2* c) {
  static constexpr int kTri[4][3] = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  double scale_p = 0, scale_c = 0;
  for (int i = 1; i < 4; ++i) {
    scale_p = std::fmax(scale_p, (p[i] - p[0]).squaredNorm());
    scale_c = std::fmax(scale_c, (c[i] - c[0]).squaredNorm());
  }
  if (!(scale_p > 1e-18) || !(scale_c > 1e-18)) return false;
  for (const auto& t : kTri) {
    const double ap = cross2(p[t[0]], p[t[1]], p[t[2]]);
    const double ac = cross2(c[t[0]], c[t[1]], c[t[2]]);
    if (std::fabs(ap) <= 1e-6 * scale_p || std::fabs(ac) <= 1e-6 * scale_c) return false;
    if ((ap > 0) != (ac > 0)) return false;
  }
  return true;
}

inline double transfer_sq(const Mat3& H, const Vec2& p, const Vec2& c) {
  const double w = H(2, 0) * p.x() + H(2, 1) * p.y() + H(2, 2);
  if (!(std::fabs(w) > 1e-12)) return std::numeric_limits<double>::infinity();
  const double iw = 1.0 / w;
  const double dx = (H(0, 0) * p.x() + H(0, 1) * p.y() + H(0, 2)) * iw - c.x();
  const double dy = (H(1, 0) * p.x() + H(1, 1) * p.y() + H(1, 2)) * iw - c.y();
  return dx * dx + dy * dy;
}

struct Score {
  std::size_t inliers = 0;
  double cost = std::numeric_limits<double>::infinity();  // MSAC: sum min(e^2, thr^2)
};

// Scores H; writes the mask if given. Stops early (returns cost inf) once the cost exceeds
// `bail` (cannot beat the best model any more).
Score score_model(const Mat3& H, std::span<const Vec2> prev, std::span<const Vec2> cur, double thr2,
                  double bail, std::uint8_t* mask) {
  Score s;
  s.cost = 0;
  const std::size_t n = prev.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double e2 = transfer_sq(H, prev[i], cur[i]);
    const bool in = e2 <= thr2;
    if (in) {
      ++s.inliers;
      s.cost += e2;
    } else {
      s.cost += thr2;
    }
    if (mask) mask[i] = in ? 1 : 0;
    if (s.cost > bail) {
      s.cost = std::numeric_limits<double>::infinity();
      return s;
    }
  }
  return s;
}

// Normalized least-squares DLT over the masked correspondences (normal equations, 9x9).
// The two DLT rows of a correspondence, r1 = [0, -p, v p] and r2 = [p, 0, -u p] with
// p = (x, y, 1), give A^T A from four symmetric 3x3 moments of p p^T weighted by 1, u, v and
// u^2 + v^2 (18 products per point instead of two 9x9 rank-one updates):
//   [ S1   0   -Su ]
//   [ 0    S1  -Sv ]
//   [ -Su -Sv   Sw ]
bool homography_ls(std::span<const Vec2> prev, std::span<const Vec2> cur, const std::uint8_t* mask, Mat3& H) {
  Norm np, nc;
  std::size_t m = 0;
  double sx = 0, sy = 0, tx = 0, ty = 0;
  for (std::size_t i = 0; i < prev.size(); ++i) {
    if (!mask[i]) continue;
    ++m;
    sx += prev[i].x();
    sy += prev[i].y();
    tx += cur[i].x();
    ty += cur[i].y();
  }
  if (m < 4) return false;
  np.cx = sx / m;
  np.cy = sy / m;
  nc.cx = tx / m;
  nc.cy = ty / m;
  double dp = 0, dc = 0;
  for (std::size_t i = 0; i < prev.size(); ++i) {
    if (!mask[i]) continue;
    const double ax = prev[i].x() - np.cx, ay = prev[i].y() - np.cy;
    const double bx = cur[i].x() - nc.cx, by = cur[i].y() - nc.cy;
    dp += std::sqrt(ax * ax + ay * ay);
    dc += std::sqrt(bx * bx + by * by);
  }
  if (!(dp > 1e-12) || !(dc > 1e-12)) return false;
  np.s = std::sqrt(2.0) * m / dp;
  nc.s = std::sqrt(2.0) * m / dc;
  // Moments: [xx, xy, x, yy, y, 1] for the weights 1, u, v, u^2 + v^2.
  double S[4][6] = {};
  for (std::size_t i = 0; i < prev.size(); ++i) {
    if (!mask[i]) continue;
    const double x = (prev[i].x() - np.cx) * np.s, y = (prev[i].y() - np.cy) * np.s;
    const double u = (cur[i].x() - nc.cx) * nc.s, v = (cur[i].y() - nc.cy) * nc.s;
    const double e[6] = {x * x, x * y, x, y * y, y, 1.0};
    const double w[4] = {1.0, u, v, u * u + v * v};
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 6; ++j) S[k][j] += w[k] * e[j];
  }
  auto sym = [](const double* a) {
    Mat3 M;
    M << a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5];
    return M;
  };
  const Mat3 S1 = sym(S[0]), Su = sym(S[1]), Sv = sym(S[2]), Sw = sym(S[3]);
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  AtA.block<3, 3>(0, 0) = S1;
  AtA.block<3, 3>(3, 3) = S1;
  AtA.block<3, 3>(0, 6) = -Su;
  AtA.block<3, 3>(6, 0) = -Su;
  AtA.block<3, 3>(3, 6) = -Sv;
  AtA.block<3, 3>(6, 3) = -Sv;
  AtA.block<3, 3>(6, 6) = Sw;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA);
  if (es.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 9, 1> h = es.eigenvectors().col(0);
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  H = nc.Tinv() * Hn * np.T();
  if (!(std::fabs(H(2, 2)) > 1e-12 * H.norm())) return false;
  H /= H(2, 2);
  return H.allFinite();
}

// Gauss-Newton (lightly damped) on sum |cur - pi(H prev)|^2 over the masked points, H(2,2) = 1.
// The Jacobian rows of a point, iw [p, 0, -pa q] and iw [0, p, -pb q] (p = (x, y, 1),
// q = (x, y), (pa, pb) = pi(H prev), iw = 1 / w), give J^T J from weighted moments of p p^T,
// p q^T and q q^T (27 sums) instead of two 8x8 rank-one updates.
void homography_refine(std::span<const Vec2> prev, std::span<const Vec2> cur, const std::uint8_t* mask,
                       Mat3& H, int iterations) {
  auto cost_of = [&](const Mat3& Hc) {
    double c = 0;
    for (std::size_t i = 0; i < prev.size(); ++i)
      if (mask[i]) c += transfer_sq(Hc, prev[i], cur[i]);
    return c;
  };
  double cost = cost_of(H);
  double lambda = 1e-6;
  for (int it = 0; it < iterations; ++it) {
    // s*[xx xy yy x y 1], s*pa*[xx xy yy x y], s*pb*[...], s*(pa^2+pb^2)*[xx xy yy],
    // iw*ra*[x y 1], iw*rb*[x y 1], iw*(pa ra + pb rb)*[x y]
    double P[6] = {}, A[5] = {}, B[5] = {}, Q[3] = {}, ga[3] = {}, gb[3] = {}, gq[2] = {};
    for (std::size_t i = 0; i < prev.size(); ++i) {
      if (!mask[i]) continue;
      const double x = prev[i].x(), y = prev[i].y();
      const double a = H(0, 0) * x + H(0, 1) * y + H(0, 2);
      const double b = H(1, 0) * x + H(1, 1) * y + H(1, 2);
      const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
      if (!(std::fabs(w) > 1e-12)) continue;
      const double iw = 1.0 / w, pa = a * iw, pb = b * iw;
      const double ra = pa - cur[i].x(), rb = pb - cur[i].y();
      const double sw = iw * iw;
      const double xx = x * x, xy = x * y, yy = y * y;
      const double e[5] = {xx, xy, yy, x, y};
      const double sa = sw * pa, sb = sw * pb;
      for (int k = 0; k < 5; ++k) {
        P[k] += sw * e[k];
        A[k] += sa * e[k];
        B[k] += sb * e[k];
      }
      P[5] += sw;
      const double sq = sw * (pa * pa + pb * pb);
      Q[0] += sq * xx;
      Q[1] += sq * xy;
      Q[2] += sq * yy;
      const double ia = iw * ra, ib = iw * rb, iq = iw * (pa * ra + pb * rb);
      ga[0] += ia * x;
      ga[1] += ia * y;
      ga[2] += ia;
      gb[0] += ib * x;
      gb[1] += ib * y;
      gb[2] += ib;
      gq[0] += iq * x;
      gq[1] += iq * y;
    }
    Eigen::Matrix<double, 8, 8> JtJ = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> Jtr;
    Mat3 Spp;
    Spp << P[0], P[1], P[3], P[1], P[2], P[4], P[3], P[4], P[5];
    Eigen::Matrix<double, 3, 2> Spa, Spb;
    Spa << A[0], A[1], A[1], A[2], A[3], A[4];
    Spb << B[0], B[1], B[1], B[2], B[3], B[4];
    JtJ.block<3, 3>(0, 0) = Spp;
    JtJ.block<3, 3>(3, 3) = Spp;
    JtJ.block<3, 2>(0, 6) = -Spa;
    JtJ.block<3, 2>(3, 6) = -Spb;
    JtJ.block<2, 3>(6, 0) = -Spa.transpose();
    JtJ.block<2, 3>(6, 3) = -Spb.transpose();
    JtJ(6, 6) = Q[0];
    JtJ(6, 7) = JtJ(7, 6) = Q[1];
    JtJ(7, 7) = Q[2];
    Jtr << ga[0], ga[1], ga[2], gb[0], gb[1], gb[2], -gq[0], -gq[1];
    bool improved = false;
    for (int tries = 0; tries < 4 && !improved; ++tries) {
      Eigen::Matrix<double, 8, 8> Am = JtJ;
      Am.diagonal() *= (1.0 + lambda);
      const Eigen::Matrix<double, 8, 1> d = Am.ldlt().solve(-Jtr);
      if (!d.allFinite()) return;
      Mat3 Hn = H;
      Hn(0, 0) += d(0); Hn(0, 1) += d(1); Hn(0, 2) += d(2);
      Hn(1, 0) += d(3); Hn(1, 1) += d(4); Hn(1, 2) += d(5);
      Hn(2, 0) += d(6); Hn(2, 1) += d(7);
      const double c = cost_of(Hn);
      if (c < cost) {
        const double rel = (cost - c) / (cost + 1e-300);
        H = Hn;
        cost = c;
        lambda = std::fmax(lambda * 0.1, 1e-9);
        improved = true;
        if (rel < 1e-6) return;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) return;
  }
}

void fail(HomographyResult& out, GeometryStatus s) {
  out.status = s;
  out.H.setIdentity();
  out.num_inliers = 0;
  out.inlier_rms = 0;
  out.inlier.fill(0);
}

}  // namespace

bool homography_from_4(const Vec2* p, const Vec2* c, Mat3& H) {
  H.setIdentity();
  if (!sample_ok(p, c)) return false;
  // Per-sample Hartley normalization, then the 8x8 system with h22 = 1 (well posed after
  // centring: the normalized homography's h22 is far from 0 for non-degenerate samples).
  Norm np, nc;
  for (int i = 0; i < 4; ++i) {
    np.cx += 0.25 * p[i].x();
    np.cy += 0.25 * p[i].y();
    nc.cx += 0.25 * c[i].x();
    nc.cy += 0.25 * c[i].y();
  }
  double dp = 0, dc = 0;
  for (int i = 0; i < 4; ++i) {
    dp += std::hypot(p[i].x() - np.cx, p[i].y() - np.cy);
    dc += std::hypot(c[i].x() - nc.cx, c[i].y() - nc.cy);
  }
  np.s = 4.0 * std::sqrt(2.0) / dp;
  nc.s = 4.0 * std::sqrt(2.0) / dc;
  Eigen::Matrix<double, 8, 9> A;
  for (int i = 0; i < 4; ++i) {
    const double x = (p[i].x() - np.cx) * np.s, y = (p[i].y() - np.cy) * np.s;
    const double u = (c[i].x() - nc.cx) * nc.s, v = (c[i].y() - nc.cy) * nc.s;
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y, -v;
  }
  // Null vector of the 8x9 system: h = [-(A8^-1 a9); 1] where A8 is the left 8x8 block, unless
  // that block is singular; then fall back to the full-pivot kernel.
  const Eigen::Matrix<double, 8, 8> A8 = A.leftCols<8>();
  Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A8);
  Eigen::Matrix<double, 9, 1> h;
  if (lu.rcond() > 1e-12) {
    h.head<8>() = lu.solve(-A.col(8));
    h(8) = 1;
  } else {
    return false;
  }
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  H = nc.Tinv() * Hn * np.T();
  if (!H.allFinite() || !(std::fabs(H(2, 2)) > 1e-12 * H.norm())) {
    H.setIdentity();
    return false;
  }
  H /= H(2, 2);
  return true;
}

double homography_transfer_error(const Mat3& H, const Vec2& p, const Vec2& c) {
  return std::sqrt(transfer_sq(H, p, c));
}

GeometryStatus estimate_homography(std::span<const Vec2> prev, std::span<const Vec2> cur,
                                   const RansacParams& params, HomographyResult& out) {
  fail(out, GeometryStatus::kOk);
  out.iterations = 0;
  out.num_points = prev.size();
  const GeometryStatus in = check_ransac_inputs(prev.size(), cur.size(), 4, params);
  if (in != GeometryStatus::kOk) {
    fail(out, in);
    return in;
  }
  const std::size_t n = prev.size();
  for (std::size_t i = 0; i < n; ++i)
    if (!finite2(prev[i]) || !finite2(cur[i])) {
      fail(out, GeometryStatus::kNonFinite);
      return out.status;
    }
  const double thr2 = params.threshold * params.threshold;
  const std::size_t min_in = ransac_min_inliers(params, n, 4);
  Prng rng(params.seed);
  std::array<std::uint8_t, kMaxCorrespondences> mask{};
  Mat3 best_H = Mat3::Identity();
  Score best;
  int needed = params.max_iterations;
  int degenerate = 0;
  int it = 0;
  for (; it < params.max_iterations && (it < needed || it < params.min_iterations); ++it) {
    std::uint32_t idx[4];
    for (int k = 0; k < 4; ++k) {
      bool dup;
      do {
        idx[k] = rng.below(static_cast<std::uint32_t>(n));
        dup = false;
        for (int j = 0; j < k; ++j) dup |= idx[j] == idx[k];
      } while (dup);
    }
    const Vec2 ps[4] = {prev[idx[0]], prev[idx[1]], prev[idx[2]], prev[idx[3]]};
    const Vec2 cs[4] = {cur[idx[0]], cur[idx[1]], cur[idx[2]], cur[idx[3]]};
    Mat3 H;
    if (!homography_from_4(ps, cs, H)) {
      ++degenerate;
      continue;
    }
    Score s = score_model(H, prev, cur, thr2, best.cost, nullptr);
    if (!(s.cost < best.cost)) continue;
    if (params.local_optimization && s.inliers >= 8) {
      // LO: iterated least squares on the consensus set (twice), keep whatever scores best.
      Mat3 Hl = H;
      for (int lo = 0; lo < 2; ++lo) {
        score_model(Hl, prev, cur, thr2, std::numeric_limits<double>::infinity(), mask.data());
        Mat3 Hr;
        if (!homography_ls(prev, cur, mask.data(), Hr)) break;
        const Score sl = score_model(Hr, prev, cur, thr2, std::numeric_limits<double>::infinity(), nullptr);
        if (!(sl.cost < s.cost)) break;
        s = sl;
        Hl = Hr;
        H = Hr;
      }
    }
    best = s;
    best_H = H;
    needed = ransac_iterations_needed(static_cast<double>(best.inliers) / n, 4, params.confidence,
                                      params.max_iterations);
  }
  out.iterations = it;
  if (best.inliers == 0 || !std::isfinite(best.cost)) {
    fail(out, degenerate >= it ? GeometryStatus::kDegenerate : GeometryStatus::kNoConsensus);
    out.iterations = it;
    return out.status;
  }
  if (best.inliers < min_in) {
    fail(out, GeometryStatus::kNoConsensus);
    out.iterations = it;
    return out.status;
  }
  if (params.local_optimization) {
    // Final polish: LS refit, Gauss-Newton on the transfer error, re-score, repeat once.
    for (int round = 0; round < 2; ++round) {
      score_model(best_H, prev, cur, thr2, std::numeric_limits<double>::infinity(), mask.data());
      Mat3 Hr = best_H;
      if (round == 0 && !homography_ls(prev, cur, mask.data(), Hr)) Hr = best_H;
      homography_refine(prev, cur, mask.data(), Hr, 6);
      if (!Hr.allFinite() || !(std::fabs(Hr(2, 2)) > 1e-12)) break;
      Hr /= Hr(2, 2);
      const Score s = score_model(Hr, prev, cur, thr2, std::numeric_limits<double>::infinity(), nullptr);
      if (s.inliers + 1 < best.inliers && !(s.cost < best.cost)) break;
      best = s;
      best_H = Hr;
    }
  }
  const Score fin = score_model(best_H, prev, cur, thr2, std::numeric_limits<double>::infinity(), out.inlier.data());
  if (fin.inliers < min_in || !best_H.allFinite()) {
    fail(out, GeometryStatus::kNoConsensus);
    out.iterations = it;
    return out.status;
  }
  out.H = best_H;
  out.num_inliers = fin.inliers;
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (out.inlier[i]) ss += transfer_sq(best_H, prev[i], cur[i]);
  out.inlier_rms = std::sqrt(ss / static_cast<double>(fin.inliers));
  out.status = GeometryStatus::kOk;
  return out.status;
}

}  // namespace kestrel::algo
