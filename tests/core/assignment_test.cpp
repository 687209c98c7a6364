#include "core/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "core/error.h"

namespace toi {
namespace {

// Every injective map of the smaller side into the larger, by brute force: the least total cost.
double brute_force_min_cost(const std::vector<double>& cost, int rows, int cols) {
  const bool by_row = rows <= cols;
  const int n = by_row ? rows : cols, m = by_row ? cols : rows;
  std::vector<int> perm(m);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {  // the first n entries of each permutation of m (repeats are harmless)
    double total = 0;
    for (int i = 0; i < n; ++i) total += by_row ? cost[i * cols + perm[i]] : cost[perm[i] * cols + i];
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

// Brute force over every matching of allowed pairs: (most pairs, least cost).
void brute_force_matching(const std::vector<double>& cost, int rows, int cols, double max_cost, int row,
                          std::vector<char>& used, int pairs, double total, int& best_pairs, double& best_total) {
  if (row == rows) {
    if (pairs > best_pairs || (pairs == best_pairs && total < best_total - 1e-12))
      best_pairs = pairs, best_total = total;
    return;
  }
  brute_force_matching(cost, rows, cols, max_cost, row + 1, used, pairs, total, best_pairs, best_total);
  for (int c = 0; c < cols; ++c) {
    const double v = cost[row * cols + c];
    if (used[c] || !(v <= max_cost)) continue;
    used[c] = 1;
    brute_force_matching(cost, rows, cols, max_cost, row + 1, used, pairs + 1, total + v, best_pairs, best_total);
    used[c] = 0;
  }
}

TEST(Assignment, HandComputedThreeByThree) {
  // The diagonal costs 4 + 5 + 6 = 15; the optimum costs 1 + 2 + 2 = 5:
  //   row 0 -> col 1 (1), row 1 -> col 0 (2), row 2 -> col 2 (2).
  const std::vector<double> cost = {4, 1, 3,
                                    2, 5, 6,
                                    3, 2, 2};
  EXPECT_EQ(min_cost_assignment(cost, 3, 3), (std::vector<int>{1, 0, 2}));
}

TEST(Assignment, MatchesBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 6;
    std::vector<double> cost(rows * cols);
    for (auto& c : cost) c = trial % 3 == 0 ? std::floor(u(rng)) : u(rng);  // ties every third trial
    const auto col_of_row = min_cost_assignment(cost, rows, cols);
    ASSERT_EQ(static_cast<int>(col_of_row.size()), rows);
    double total = 0;
    std::vector<char> used(cols, 0);
    int assigned = 0;
    for (int r = 0; r < rows; ++r) {
      if (col_of_row[r] < 0) continue;
      ASSERT_LT(col_of_row[r], cols);
      ASSERT_FALSE(used[col_of_row[r]]) << "column given twice";
      used[col_of_row[r]] = 1;
      total += cost[r * cols + col_of_row[r]];
      ++assigned;
    }
    EXPECT_EQ(assigned, std::min(rows, cols));
    EXPECT_NEAR(total, brute_force_min_cost(cost, rows, cols), 1e-9) << rows << " x " << cols;
  }
}

TEST(Assignment, MaxMatchingPrefersMorePairsThenLessCost) {
  // Row 0 could take col 0 at 0.1, but then row 1 (which only allows col 0) is left out:
  // two pairs at 0.4 + 0.3 beat one pair at 0.1.
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> cost = {0.1, 0.4,
                                    0.3, inf};
  const auto pairs = max_matching_min_cost(cost, 2, 2, 0.5);
  EXPECT_EQ(pairs, (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}}));
  // Above max_cost a pair is never made, even when it is the only one.
  EXPECT_TRUE(max_matching_min_cost({0.7}, 1, 1, 0.5).empty());
  EXPECT_TRUE(max_matching_min_cost({}, 0, 3, 0.5).empty());
}

TEST(Assignment, MaxMatchingMatchesBruteForceOnRandomGatedMatrices) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 5, cols = 1 + (trial / 5) % 6;
    std::vector<double> cost(rows * cols);
    for (auto& c : cost) c = u(rng);
    const double max_cost = 0.5;
    const auto pairs = max_matching_min_cost(cost, rows, cols, max_cost);
    double total = 0;
    for (auto [r, c] : pairs) {
      ASSERT_LE(cost[r * cols + c], max_cost);
      total += cost[r * cols + c];
    }
    std::vector<char> used(cols, 0);
    int best_pairs = -1;
    double best_total = 0;
    brute_force_matching(cost, rows, cols, max_cost, 0, used, 0, 0.0, best_pairs, best_total);
    EXPECT_EQ(static_cast<int>(pairs.size()), best_pairs) << rows << " x " << cols;
    EXPECT_NEAR(total, best_total, 1e-9) << rows << " x " << cols;
  }
}

TEST(Assignment, RefusesNonFiniteCostsAndWrongShapes) {
  EXPECT_THROW(min_cost_assignment({1, std::nan("")}, 1, 2), Error);
  EXPECT_THROW(min_cost_assignment({1, 2, 3}, 2, 2), Error);
  EXPECT_EQ(min_cost_assignment({}, 2, 0), (std::vector<int>{-1, -1}));
}

}  // namespace
}  // namespace toi
