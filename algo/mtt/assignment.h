// Optimal rectangular assignment (Hungarian method, Kuhn-Munkres with shortest augmenting paths
// and potentials, O(rows^2 * cols)) on a fixed-capacity cost matrix, for global-nearest-neighbour
// association. Rows are tracks, columns are measurements; pairs outside the gate are forbidden.
// Every row also gets a private "unassigned" column at cost `miss_cost`, so a solution always
// exists and a track takes a measurement only if that is cheaper than missing. No heap.
#pragma once
#include <array>
#include <cstddef>
#include <limits>

namespace kestrel::algo::mtt {

template <std::size_t MaxRows, std::size_t MaxCols>
class GatedAssignment {
 public:
  static constexpr double kForbidden = std::numeric_limits<double>::infinity();

  // Sets the problem size (rows <= MaxRows, cols <= MaxCols) and forbids every pair.
  bool reset(std::size_t rows, std::size_t cols) {
    if (rows > MaxRows || cols > MaxCols) return false;
    rows_ = rows;
    cols_ = cols;
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t j = 0; j < cols; ++j) cost_[i][j] = kForbidden;
    return true;
  }
  void set(std::size_t r, std::size_t c, double cost) { cost_[r][c] = cost; }

  // Solves; result(r) is the column of row r or -1 (missed). Returns the total cost.
  double solve(double miss_cost) {
    const std::size_t n = rows_;
    const std::size_t m = cols_ + rows_;  // + one private miss column per row
    if (n == 0) return 0.0;
    // 1-indexed potentials, as in the classical formulation.
    for (std::size_t j = 0; j <= m; ++j) { v_[j] = 0; p_[j] = 0; way_[j] = 0; }
    for (std::size_t i = 0; i <= n; ++i) u_[i] = 0;
    for (std::size_t i = 1; i <= n; ++i) {
      p_[0] = i;
      std::size_t j0 = 0;
      for (std::size_t j = 0; j <= m; ++j) { minv_[j] = kForbidden; used_[j] = false; }
      do {
        used_[j0] = true;
        const std::size_t i0 = p_[j0];
        double delta = kForbidden;
        std::size_t j1 = 0;
        for (std::size_t j = 1; j <= m; ++j) {
          if (used_[j]) continue;
          const double cur = cell(i0 - 1, j - 1, miss_cost) - u_[i0] - v_[j];
          if (cur < minv_[j]) { minv_[j] = cur; way_[j] = j0; }
          if (minv_[j] < delta) { delta = minv_[j]; j1 = j; }
        }
        if (j1 == 0) break;  // cannot happen: the row's own miss column is always finite
        for (std::size_t j = 0; j <= m; ++j) {
          if (used_[j]) { u_[p_[j]] += delta; v_[j] -= delta; }
          else { minv_[j] -= delta; }
        }
        j0 = j1;
      } while (p_[j0] != 0);
      do {
        const std::size_t j1 = way_[j0];
        p_[j0] = p_[j1];
        j0 = j1;
      } while (j0 != 0);
    }
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) result_[i] = -1;
    for (std::size_t j = 1; j <= m; ++j) {
      if (p_[j] == 0) continue;
      const std::size_t r = p_[j] - 1;
      total += cell(r, j - 1, miss_cost);
      result_[r] = (j - 1 < cols_) ? static_cast<int>(j - 1) : -1;
    }
    return total;
  }
  int result(std::size_t r) const { return result_[r]; }

 private:
  double cell(std::size_t r, std::size_t c, double miss_cost) const {
    if (c < cols_) return cost_[r][c];
    return (c - cols_ == r) ? miss_cost : kForbidden;
  }
  static constexpr std::size_t kM = MaxCols + MaxRows + 1;
  std::array<std::array<double, MaxCols>, MaxRows> cost_{};
  std::array<double, MaxRows + 1> u_{};
  std::array<double, kM> v_{}, minv_{};
  std::array<std::size_t, kM> p_{}, way_{};
  std::array<bool, kM> used_{};
  std::array<int, MaxRows> result_{};
  std::size_t rows_ = 0, cols_ = 0;
};

}  // namespace kestrel::algo::mtt
