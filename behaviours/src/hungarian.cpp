#include "roleswap/behaviours/hungarian.hpp"

#include <cmath>
#include <limits>

namespace roleswap::behaviours {

// Kuhn-Munkres with row and column potentials, adding one row at a time and growing an alternating
// tree by Dijkstra-like relaxation (O(rows^2 * cols)). Indices are 1-based inside, 0 is a sentinel.
bool min_cost_assignment(std::span<const double> cost, std::size_t rows, std::size_t cols,
                         AssignmentSolution& out) {
  if (rows == 0 || rows > cols || cols > kMaxAssignmentSize || cost.size() < rows * cols) return false;
  for (std::size_t k = 0; k < rows * cols; ++k)
    if (!std::isfinite(cost[k])) return false;
  constexpr std::size_t N = kMaxAssignmentSize + 1;
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::array<double, N> u{}, v{};
  std::array<std::size_t, N> p{}, way{};  // p[j]: row matched to column j (0 = none)
  const auto a = [&](std::size_t i, std::size_t j) { return cost[(i - 1) * cols + (j - 1)]; };
  for (std::size_t i = 1; i <= rows; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::array<double, N> minv;
    std::array<bool, N> used{};
    minv.fill(inf);
    do {
      used[j0] = true;
      const std::size_t i0 = p[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= cols; ++j) {
        if (used[j]) continue;
        const double cur = a(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= cols; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // augment along the alternating path
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  AssignmentSolution sol;
  for (std::size_t j = 1; j <= cols; ++j)
    if (p[j] != 0) sol.column_of_row[p[j] - 1] = j - 1;
  for (std::size_t r = 0; r < rows; ++r) sol.cost += cost[r * cols + sol.column_of_row[r]];
  out = sol;
  return true;
}

}  // namespace roleswap::behaviours
