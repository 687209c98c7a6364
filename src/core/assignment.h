#pragma once
// Optimal assignment (the Hungarian method with potentials, O(n^2 m)), shared by the tracker's
// association (track/) and the MOTChallenge metrics' per-frame and identity matching (eval/).
// Standard library only. Costs are row-major [rows x cols].
#include <utility>
#include <vector>

namespace toi {

// The assignment of min(rows, cols) pairs with the least total cost: result[r] is the column
// given to row r, or -1 (only when rows > cols). Every cost must be finite; throws toi::Error
// otherwise or when cost.size() != rows * cols.
std::vector<int> min_cost_assignment(const std::vector<double>& cost, int rows, int cols);

// Pairs (row, col) with cost <= max_cost only: among those, the largest number of pairs, and of
// those the least total cost (as the MOTChallenge devkit's matching, and the tracker's
// association by IoU, where a pair below the IoU threshold is no match). Costs above max_cost
// (or not finite) are never paired. Pairs are sorted by row.
std::vector<std::pair<int, int>> max_matching_min_cost(const std::vector<double>& cost, int rows,
                                                       int cols, double max_cost);

}  // namespace toi
