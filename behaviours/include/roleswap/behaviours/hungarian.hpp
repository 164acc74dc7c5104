// Minimum-cost assignment (the Hungarian algorithm, Kuhn-Munkres with potentials, O(rows^2 * cols)).
#pragma once

#include <array>
#include <cstddef>
#include <span>

namespace roleswap::behaviours {

inline constexpr std::size_t kMaxAssignmentSize = 16;

struct AssignmentSolution {
  double cost = 0.0;
  /// column_of_row[r] is the column given to row r (rows < cols leaves some columns unused).
  std::array<std::size_t, kMaxAssignmentSize> column_of_row{};
};

/// Gives each of `rows` rows a distinct column, minimising the summed cost. `cost` is row-major
/// with `cols` entries per row; 1 <= rows <= cols <= kMaxAssignmentSize; costs must be finite.
/// No allocation. Returns false (leaving `out` untouched) on bad sizes or non-finite costs.
bool min_cost_assignment(std::span<const double> cost, std::size_t rows, std::size_t cols,
                         AssignmentSolution& out);

}  // namespace roleswap::behaviours
