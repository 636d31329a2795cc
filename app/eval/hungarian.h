// Rectangular linear assignment (Hungarian / Kuhn-Munkres, O(n^2 m) shortest augmenting path
// with potentials). Used by the evaluation tools (host side, not the flight loop): the per-frame
// CLEAR-MOT matching and the global IDF1 identity matching. Heap use is fine here.
#pragma once
#include <cstddef>
#include <vector>

namespace kestrel::app::eval {

// cost is rows x cols, row-major. Returns, for each row, the assigned column or -1 (rows > cols
// leaves rows - cols unassigned). Minimises the total cost over a maximum-cardinality assignment;
// callers forbid a pair by giving it a cost of kForbidden and dropping such pairs afterwards.
constexpr double kForbidden = 1e12;
std::vector<int> hungarian(const std::vector<double>& cost, std::size_t rows, std::size_t cols);

}  // namespace kestrel::app::eval
