// Essential-matrix RANSAC with the 5-point minimal solver: see essential.h.
//
// Minimal solver (derivation, written for this file): the 5 epipolar rows x2^T E x1 = 0 leave
// a 4-dimensional null space E = x X + y Y + z Z + W. The 10 cubic constraints (det E = 0 and
// the 9 entries of 2 E E^T E - tr(E E^T) E) are expanded over the 20 monomials of degree <= 3 in
// graded-reverse-lexicographic order (x > y > z):
//   x^3 x^2y xy^2 y^3 x^2z xyz y^2z xz^2 yz^2 z^3 | x^2 xy y^2 xz yz z^2 x y z 1
// Generic 5-point instances have 10 solutions and no constraint of degree <= 2, so the 10
// monomials of degree <= 2 are a basis of the quotient ring and Gauss-Jordan elimination of the
// cubic block expresses every cubic in that basis. Multiplication by x maps each basis monomial
// either to another basis monomial (x*x = x^2, x*y = xy, x*z = xz, x*1 = x) or to a cubic
// (x*x^2 = x^3, x*xy = x^2y, x*y^2 = xy^2, x*xz = x^2z, x*yz = xyz, x*z^2 = xz^2), which gives the
// 10x10 action matrix A with A b(s) = x(s) b(s); its eigenvectors, scaled so that the last entry
// (monomial 1) is 1, hold (x, y, z) of each solution in entries 6, 7, 8.
#include "algo/geometry/essential.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace kestrel::algo {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// ---- polynomial bookkeeping for the minimal solver ----------------------------------------
struct MonoTable {
  int idx[4][4][4];
  int ex[20][3];
};
constexpr MonoTable make_table() {
  MonoTable t{};
  constexpr int order[20][3] = {{3, 0, 0}, {2, 1, 0}, {1, 2, 0}, {0, 3, 0}, {2, 0, 1}, {1, 1, 1}, {0, 2, 1},
                                {1, 0, 2}, {0, 1, 2}, {0, 0, 3}, {2, 0, 0}, {1, 1, 0}, {0, 2, 0}, {1, 0, 1},
                                {0, 1, 1}, {0, 0, 2}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c) t.idx[a][b][c] = -1;
  for (int i = 0; i < 20; ++i) {
    t.ex[i][0] = order[i][0];
    t.ex[i][1] = order[i][1];
    t.ex[i][2] = order[i][2];
    t.idx[order[i][0]][order[i][1]][order[i][2]] = i;
  }
  return t;
}
constexpr MonoTable kMono = make_table();
// Linear polynomial: coefficients of x, y, z, 1.
constexpr int kLinEx[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};

using Lin = std::array<double, 4>;
using Poly = std::array<double, 20>;

Poly mul_ll(const Lin& a, const Lin& b) {
  Poly p{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      p[kMono.idx[kLinEx[i][0] + kLinEx[j][0]][kLinEx[i][1] + kLinEx[j][1]][kLinEx[i][2] + kLinEx[j][2]]] +=
          a[i] * b[j];
  return p;
}
// (degree <= 2 polynomial) * linear -> degree <= 3.
void mul_ql_acc(const Poly& q, const Lin& l, double s, Poly& out) {
  for (int k = 10; k < 20; ++k) {
    const double qk = q[k] * s;
    if (qk == 0.0) continue;
    for (int j = 0; j < 4; ++j)
      out[kMono.idx[kMono.ex[k][0] + kLinEx[j][0]][kMono.ex[k][1] + kLinEx[j][1]][kMono.ex[k][2] + kLinEx[j][2]]] +=
          qk * l[j];
  }
}
void add_scaled(Poly& a, const Poly& b, double s) {
  for (int i = 0; i < 20; ++i) a[i] += s * b[i];
}

bool finite2(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

inline double sampson_sq(const Mat3& E, const Vec2& p, const Vec2& c) {
  const double ex0 = E(0, 0) * p.x() + E(0, 1) * p.y() + E(0, 2);
  const double ex1 = E(1, 0) * p.x() + E(1, 1) * p.y() + E(1, 2);
  const double ex2 = E(2, 0) * p.x() + E(2, 1) * p.y() + E(2, 2);
  const double et0 = E(0, 0) * c.x() + E(1, 0) * c.y() + E(2, 0);
  const double et1 = E(0, 1) * c.x() + E(1, 1) * c.y() + E(2, 1);
  const double num = c.x() * ex0 + c.y() * ex1 + ex2;
  const double den = ex0 * ex0 + ex1 * ex1 + et0 * et0 + et1 * et1;
  if (!(den > 1e-300)) return num == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return num * num / den;
}

struct Score {
  std::size_t inliers = 0;
  double cost = std::numeric_limits<double>::infinity();
};

Score score_model(const Mat3& E, std::span<const Vec2> prev, std::span<const Vec2> cur, double thr2,
                  double bail, std::uint8_t* mask) {
  Score s;
  s.cost = 0;
  for (std::size_t i = 0; i < prev.size(); ++i) {
    const double e2 = sampson_sq(E, prev[i], cur[i]);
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

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Gauss-Newton on the Sampson residuals r_i = x2^T [t]x R x1 / sqrt(den_i) (den_i frozen per
// iteration), over R <- exp([w]x) R, t <- normalize(t + B tau). Returns the refined pair.
void essential_refine(std::span<const Vec2> prev, std::span<const Vec2> cur, const std::uint8_t* mask, Mat3& R,
                      Vec3& t, int iterations) {
  auto cost_of = [&](const Mat3& Rc, const Vec3& tc) {
    const Mat3 E = skew(tc) * Rc;
    double c = 0;
    for (std::size_t i = 0; i < prev.size(); ++i)
      if (mask[i]) c += sampson_sq(E, prev[i], cur[i]);
    return c;
  };
  double cost = cost_of(R, t);
  double lambda = 1e-6;
  for (int it = 0; it < iterations; ++it) {
    // Basis of the tangent plane of the unit sphere at t.
    Vec3 b1 = t.unitOrthogonal();
    Vec3 b2 = t.cross(b1).normalized();
    const Mat3 E = skew(t) * R;
    Eigen::Matrix<double, 5, 5> JtJ = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> Jtr = Eigen::Matrix<double, 5, 1>::Zero();
    Eigen::Matrix<double, 5, 1> j;
    for (std::size_t i = 0; i < prev.size(); ++i) {
      if (!mask[i]) continue;
      const Vec3 x1(prev[i].x(), prev[i].y(), 1.0), x2(cur[i].x(), cur[i].y(), 1.0);
      const Vec3 ex = E * x1, etx = E.transpose() * x2;
      const double den = ex(0) * ex(0) + ex(1) * ex(1) + etx(0) * etx(0) + etx(1) * etx(1);
      if (!(den > 1e-300)) continue;
      const double is = 1.0 / std::sqrt(den);
      const double r = x2.dot(ex) * is;
      const Vec3 a = R * x1;
      const Vec3 dw = a.cross(x2.cross(t)) * is;
      const Vec3 ax2 = a.cross(x2);
      j << dw(0), dw(1), dw(2), b1.dot(ax2) * is, b2.dot(ax2) * is;
      JtJ.selfadjointView<Eigen::Upper>().rankUpdate(j);
      Jtr += j * r;
    }
    JtJ.triangularView<Eigen::StrictlyLower>() = JtJ.transpose();
    bool improved = false;
    for (int tries = 0; tries < 4 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() *= (1.0 + lambda);
      A.diagonal().array() += 1e-15;
      const Eigen::Matrix<double, 5, 1> d = A.ldlt().solve(-Jtr);
      if (!d.allFinite()) return;
      const Vec3 w = d.head<3>();
      const double ang = w.norm();
      Mat3 Rn = R;
      if (ang > 0) Rn = Eigen::AngleAxisd(ang, w / ang).toRotationMatrix() * R;
      const Vec3 tn = (t + d(3) * b1 + d(4) * b2).normalized();
      const double c = cost_of(Rn, tn);
      if (c < cost) {
        const double rel = (cost - c) / (cost + 1e-300);
        R = Rn;
        t = tn;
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

void fail(EssentialResult& out, GeometryStatus s) {
  out.status = s;
  out.E.setZero();
  out.R.setIdentity();
  out.t.setZero();
  out.pose_valid = false;
  out.num_inliers = 0;
  out.inlier_rms = 0;
  out.inlier.fill(0);
}

}  // namespace

double sampson_distance(const Mat3& E, const Vec2& prev, const Vec2& cur) {
  return std::sqrt(sampson_sq(E, prev, cur));
}

int essential_from_5(const Vec2* p, const Vec2* c, std::array<Mat3, 10>& Es) {
  Eigen::Matrix<double, 9, 5> At;
  for (int i = 0; i < 5; ++i) {
    const double x1[3] = {p[i].x(), p[i].y(), 1.0};
    const double x2[3] = {c[i].x(), c[i].y(), 1.0};
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) At(3 * r + s, i) = x2[r] * x1[s];
  }
  Eigen::HouseholderQR<Eigen::Matrix<double, 9, 5>> qr(At);
  const Eigen::Matrix<double, 9, 9> Q = qr.householderQ();
  // Rank check: the 5 rows must be independent.
  const double d0 = std::fabs(qr.matrixQR()(0, 0));
  if (!(d0 > 0) || !std::isfinite(d0)) return 0;
  for (int k = 1; k < 5; ++k)
    if (!(std::fabs(qr.matrixQR()(k, k)) > 1e-10 * d0)) return 0;
  // E_rs = x X_rs + y Y_rs + z Z_rs + W_rs with X..W the null-space columns 5..8.
  Lin e[3][3];
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) e[r][s] = {Q(3 * r + s, 5), Q(3 * r + s, 6), Q(3 * r + s, 7), Q(3 * r + s, 8)};
  Eigen::Matrix<double, 10, 20> C;
  // det(E) = e00 (e11 e22 - e12 e21) - e01 (e10 e22 - e12 e20) + e02 (e10 e21 - e11 e20)
  {
    Poly det{};
    Poly c0 = mul_ll(e[1][1], e[2][2]);
    add_scaled(c0, mul_ll(e[1][2], e[2][1]), -1);
    Poly c1 = mul_ll(e[1][0], e[2][2]);
    add_scaled(c1, mul_ll(e[1][2], e[2][0]), -1);
    Poly c2 = mul_ll(e[1][0], e[2][1]);
    add_scaled(c2, mul_ll(e[1][1], e[2][0]), -1);
    mul_ql_acc(c0, e[0][0], 1, det);
    mul_ql_acc(c1, e[0][1], -1, det);
    mul_ql_acc(c2, e[0][2], 1, det);
    for (int k = 0; k < 20; ++k) C(0, k) = det[k];
  }
  Poly eet[3][3];
  for (int r = 0; r < 3; ++r)
    for (int s = r; s < 3; ++s) {
      Poly q{};
      for (int k = 0; k < 3; ++k) add_scaled(q, mul_ll(e[r][k], e[s][k]), 1);
      eet[r][s] = q;
      eet[s][r] = q;
    }
  Poly tr{};
  for (int k = 0; k < 3; ++k) add_scaled(tr, eet[k][k], 1);
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) {
      Poly m{};
      for (int k = 0; k < 3; ++k) mul_ql_acc(eet[r][k], e[k][s], 2.0, m);
      mul_ql_acc(tr, e[r][s], -1.0, m);
      for (int k = 0; k < 20; ++k) C(1 + 3 * r + s, k) = m[k];
    }
  const Eigen::Matrix<double, 10, 10> Cc = C.leftCols<10>();
  const Eigen::Matrix<double, 10, 10> Cr = C.rightCols<10>();
  Eigen::PartialPivLU<Eigen::Matrix<double, 10, 10>> lu(Cc);
  const Eigen::Matrix<double, 10, 10> G = lu.solve(Cr);
  if (!G.allFinite()) return 0;
  Eigen::Matrix<double, 10, 10> A = Eigen::Matrix<double, 10, 10>::Zero();
  A.row(0) = -G.row(0);  // x * x^2 = x^3
  A.row(1) = -G.row(1);  // x * xy  = x^2y
  A.row(2) = -G.row(2);  // x * y^2 = xy^2
  A.row(3) = -G.row(4);  // x * xz  = x^2z
  A.row(4) = -G.row(5);  // x * yz  = xyz
  A.row(5) = -G.row(7);  // x * z^2 = xz^2
  A(6, 0) = 1;           // x * x = x^2
  A(7, 1) = 1;           // x * y = xy
  A(8, 3) = 1;           // x * z = xz
  A(9, 6) = 1;           // x * 1 = x
  // Eigenvalues only (real Schur form), then each real eigenvector by two steps of inverse
  // iteration: several times cheaper than the complex eigenvector computation.
  Eigen::EigenSolver<Eigen::Matrix<double, 10, 10>> es(A, false);
  if (es.info() != Eigen::Success) return 0;
  int n = 0;
  const auto& evals = es.eigenvalues();
  for (int k = 0; k < 10; ++k) {
    const double lam = evals(k).real();
    if (std::fabs(evals(k).imag()) > 1e-8 * (1.0 + std::fabs(lam))) continue;
    // Skip repeated real roots (same solution twice).
    bool dup = false;
    for (int j = 0; j < k; ++j)
      dup |= std::fabs(evals(j).imag()) <= 1e-8 * (1.0 + std::fabs(evals(j).real())) &&
             std::fabs(evals(j).real() - lam) <= 1e-12 * (1.0 + std::fabs(lam));
    if (dup) continue;
    Eigen::Matrix<double, 10, 10> S = A;
    S.diagonal().array() -= lam + 1e-9 * (1.0 + std::fabs(lam));
    Eigen::PartialPivLU<Eigen::Matrix<double, 10, 10>> slu(S);
    Eigen::Matrix<double, 10, 1> v = Eigen::Matrix<double, 10, 1>::Ones();
    for (int iter = 0; iter < 2; ++iter) {
      v = slu.solve(v);
      const double vn = v.norm();
      if (!(vn > 0) || !std::isfinite(vn)) break;
      v /= vn;
    }
    if (!v.allFinite() || !(std::fabs(v(9)) > 1e-14)) continue;
    const double x = v(6) / v(9);
    const double y = v(7) / v(9);
    const double z = v(8) / v(9);
    Mat3 E;
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) E(r, s) = x * e[r][s][0] + y * e[r][s][1] + z * e[r][s][2] + e[r][s][3];
    if (!E.allFinite()) continue;
    const double nrm = E.norm();
    if (!(nrm > 1e-300)) continue;
    Es[n++] = E * (std::sqrt(2.0) / nrm);
  }
  return n;
}

namespace {
// Correspondences (mask may be null: all) triangulated in front of both cameras by (R, t).
std::size_t count_in_front(const Mat3& R, const Vec3& t, std::span<const Vec2> prev, std::span<const Vec2> cur,
                           const std::uint8_t* mask) {
  std::size_t good = 0;
  for (std::size_t i = 0; i < prev.size(); ++i) {
    if (mask && !mask[i]) continue;
    // Z1 R x1 + t = Z2 x2, least squares in (Z1, Z2).
    const Vec3 a = R * Vec3(prev[i].x(), prev[i].y(), 1.0);
    const Vec3 b(cur[i].x(), cur[i].y(), 1.0);
    const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b);
    const double at = a.dot(t), bt = b.dot(t);
    const double det = aa * bb - ab * ab;
    if (!(std::fabs(det) > 1e-14)) continue;
    // [aa -ab; -ab bb] [Z1; Z2] = [-at; bt]
    const double z1 = (-at * bb + ab * bt) / det;
    const double z2 = (aa * bt - ab * at) / det;
    if (z1 > 0 && z2 > 0) ++good;
  }
  return good;
}
}  // namespace

std::size_t decompose_essential(const Mat3& E, std::span<const Vec2> prev, std::span<const Vec2> cur,
                                const std::uint8_t* mask, Mat3& R, Vec3& t) {
  R.setIdentity();
  t.setZero();
  if (prev.size() != cur.size() || !E.allFinite()) return 0;
  Eigen::JacobiSVD<Mat3> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) U.col(2) *= -1;
  if (V.determinant() < 0) V.col(2) *= -1;
  Mat3 W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Mat3 Ra = U * W * V.transpose();
  const Mat3 Rb = U * W.transpose() * V.transpose();
  const Vec3 tu = U.col(2);
  const Mat3 Rs[4] = {Ra, Ra, Rb, Rb};
  const Vec3 ts[4] = {tu, -tu, tu, -tu};
  std::size_t best = 0;
  int best_k = -1;
  for (int k = 0; k < 4; ++k) {
    const std::size_t good = count_in_front(Rs[k], ts[k], prev, cur, mask);
    if (good > best) {
      best = good;
      best_k = k;
    }
  }
  if (best_k >= 0) {
    R = Rs[best_k];
    t = ts[best_k];
  }
  return best;
}

GeometryStatus estimate_essential(std::span<const Vec2> prev, std::span<const Vec2> cur, const RansacParams& params,
                                  EssentialResult& out) {
  fail(out, GeometryStatus::kOk);
  out.iterations = 0;
  out.num_points = prev.size();
  const GeometryStatus in = check_ransac_inputs(prev.size(), cur.size(), 5, params);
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
  const std::size_t min_in = ransac_min_inliers(params, n, 5);
  std::array<std::uint8_t, kMaxCorrespondences> scratch_mask;
  Prng rng(params.seed);
  Mat3 best_E = Mat3::Zero();
  Score best;
  int needed = params.max_iterations;
  int degenerate = 0;
  int it = 0;
  std::array<Mat3, 10> Es;
  for (; it < params.max_iterations && (it < needed || it < params.min_iterations); ++it) {
    std::uint32_t idx[5];
    for (int k = 0; k < 5; ++k) {
      bool dup;
      do {
        idx[k] = rng.below(static_cast<std::uint32_t>(n));
        dup = false;
        for (int j = 0; j < k; ++j) dup |= idx[j] == idx[k];
      } while (dup);
    }
    Vec2 ps[5], cs[5];
    bool same = false;
    for (int k = 0; k < 5; ++k) {
      ps[k] = prev[idx[k]];
      cs[k] = cur[idx[k]];
      for (int j = 0; j < k; ++j)
        same |= (ps[j] - ps[k]).squaredNorm() < 1e-18 || (cs[j] - cs[k]).squaredNorm() < 1e-18;
    }
    const int m = same ? 0 : essential_from_5(ps, cs, Es);
    if (m == 0) {
      ++degenerate;
      continue;
    }
    bool improved = false;
    for (int k = 0; k < m; ++k) {
      const Score s = score_model(Es[k], prev, cur, thr2, best.cost, nullptr);
      if (s.cost < best.cost) {
        best = s;
        best_E = Es[k];
        improved = true;
      }
    }
    if (improved)
      needed = ransac_iterations_needed(static_cast<double>(best.inliers) / n, 5, params.confidence,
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
  Score fin = score_model(best_E, prev, cur, thr2, std::numeric_limits<double>::infinity(), out.inlier.data());
  Mat3 R;
  Vec3 t;
  std::size_t front = decompose_essential(best_E, prev, cur, out.inlier.data(), R, t);
  if (params.local_optimization && front > 0) {
    bool refined = false;
    for (int round = 0; round < 2; ++round) {
      Mat3 Rr = R;
      Vec3 tr = t;
      essential_refine(prev, cur, out.inlier.data(), Rr, tr, 8);
      const Mat3 Er = skew(tr) * Rr;
      if (!Er.allFinite()) break;
      // One pass scores the refit and writes its mask into the scratch; kept only if better.
      const Score s = score_model(Er, prev, cur, thr2, std::numeric_limits<double>::infinity(), scratch_mask.data());
      if (!(s.cost < best.cost)) break;
      std::size_t changed = 0;
      for (std::size_t i = 0; i < n; ++i) changed += out.inlier[i] != scratch_mask[i];
      best = s;
      fin = s;
      best_E = Er;
      R = Rr;
      t = tr;
      refined = true;
      std::copy(scratch_mask.begin(), scratch_mask.begin() + static_cast<std::ptrdiff_t>(n), out.inlier.begin());
      if (changed == 0) break;  // same inliers: another round would refit the same set
    }
    // The refined (R, t) is the decomposition of best_E = [t]x R that the refinement followed;
    // its cheirality count decides (the full 4-candidate test only if it fails).
    if (refined) {
      front = count_in_front(R, t, prev, cur, out.inlier.data());
      if (2 * front <= fin.inliers) front = decompose_essential(best_E, prev, cur, out.inlier.data(), R, t);
    }
  }
  if (fin.inliers < min_in || !best_E.allFinite()) {
    fail(out, GeometryStatus::kNoConsensus);
    out.iterations = it;
    return out.status;
  }
  out.E = best_E * (std::sqrt(2.0) / best_E.norm());
  out.num_inliers = fin.inliers;
  out.R = R;
  out.t = t;
  out.pose_valid = 2 * front > fin.inliers;
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (out.inlier[i]) ss += sampson_sq(out.E, prev[i], cur[i]);
  out.inlier_rms = std::sqrt(ss / static_cast<double>(fin.inliers));
  out.status = GeometryStatus::kOk;
  return out.status;
}

}  // namespace kestrel::algo
