// The Hungarian algorithm against brute force.
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <vector>

#include "roleswap/behaviours/hungarian.hpp"

using namespace roleswap::behaviours;

namespace {
// Minimum over every injective map rows -> cols (cols choose rows, permuted).
double brute_force(const std::vector<double>& cost, std::size_t rows, std::size_t cols) {
  std::vector<std::size_t> perm(cols);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double c = 0.0;
    for (std::size_t r = 0; r < rows; ++r) c += cost[r * cols + perm[r]];
    best = std::min(best, c);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}
}  // namespace

TEST(Hungarian, SolvesAKnownSquareInstance) {
  const std::vector<double> cost = {4, 1, 3,  //
                                    2, 0, 5,  //
                                    3, 2, 2};
  AssignmentSolution s;
  ASSERT_TRUE(min_cost_assignment(cost, 3, 3, s));
  EXPECT_DOUBLE_EQ(s.cost, 5.0);  // 1 + 2 + 2
  EXPECT_EQ(s.column_of_row[0], 1u);
  EXPECT_EQ(s.column_of_row[1], 0u);
  EXPECT_EQ(s.column_of_row[2], 2u);
}

TEST(Hungarian, SolvesARectangularInstance) {
  const std::vector<double> cost = {10, 1, 7, 3,  //
                                    2, 9, 8, 1};
  AssignmentSolution s;
  ASSERT_TRUE(min_cost_assignment(cost, 2, 4, s));
  EXPECT_DOUBLE_EQ(s.cost, 2.0);  // row 0 -> col 1, row 1 -> col 3
  EXPECT_EQ(s.column_of_row[0], 1u);
  EXPECT_EQ(s.column_of_row[1], 3u);
}

TEST(Hungarian, RefusesBadSizesAndNonFiniteCosts) {
  AssignmentSolution s;
  const std::vector<double> c = {1, 2, 3, 4};
  EXPECT_FALSE(min_cost_assignment(c, 0, 2, s));
  EXPECT_FALSE(min_cost_assignment(c, 2, 1, s));   // more rows than columns
  EXPECT_FALSE(min_cost_assignment(c, 2, 3, s));   // too few costs
  EXPECT_FALSE(min_cost_assignment(c, 17, 17, s)); // too large
  const std::vector<double> bad = {1, std::numeric_limits<double>::quiet_NaN(), 3, 4};
  EXPECT_FALSE(min_cost_assignment(bad, 2, 2, s));
}

RC_GTEST_PROP(HungarianProperties, MatchesBruteForceOnRandomSmallInstances, ()) {
  const auto rows = *rc::gen::inRange<std::size_t>(1, 6);
  const auto cols = *rc::gen::inRange<std::size_t>(rows, 7);
  std::vector<double> cost(rows * cols);
  for (auto& c : cost) c = *rc::gen::inRange(-1000, 1000) / 10.0;
  AssignmentSolution s;
  RC_ASSERT(min_cost_assignment(cost, rows, cols, s));
  // A valid injective assignment whose cost is what it says and is the minimum.
  std::vector<bool> used(cols, false);
  double c = 0.0;
  for (std::size_t r = 0; r < rows; ++r) {
    RC_ASSERT(s.column_of_row[r] < cols);
    RC_ASSERT(!used[s.column_of_row[r]]);
    used[s.column_of_row[r]] = true;
    c += cost[r * cols + s.column_of_row[r]];
  }
  RC_ASSERT(std::fabs(c - s.cost) < 1e-9);
  RC_ASSERT(std::fabs(s.cost - brute_force(cost, rows, cols)) < 1e-9);
}
