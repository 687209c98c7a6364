#include "core/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"

namespace toi {
namespace {

// Hungarian method with row/column potentials for n <= m (e-maxx formulation, 1-based inside).
// a(i, j) is the cost of row i, column j (0-based). Returns the column of each row.
template <class Cost>
std::vector<int> hungarian(int n, int m, const Cost& a) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(m + 1, 0);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);  // p[j]: row matched to column j (0 = none)
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {  // grow the alternating tree from row i until it reaches a free column
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) u[p[j]] += delta, v[j] -= delta;
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // flip the augmenting path
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (int j = 1; j <= m; ++j)
    if (p[j] != 0) col_of_row[p[j] - 1] = j - 1;
  return col_of_row;
}

void check_shape(const std::vector<double>& cost, int rows, int cols) {
  if (rows < 0 || cols < 0 || cost.size() != static_cast<size_t>(rows) * static_cast<size_t>(cols))
    throw Error("assignment: expected a " + std::to_string(rows) + " x " + std::to_string(cols) +
                " cost matrix, got " + std::to_string(cost.size()) + " values");
}

}  // namespace

std::vector<int> min_cost_assignment(const std::vector<double>& cost, int rows, int cols) {
  check_shape(cost, rows, cols);
  for (double c : cost)
    if (!std::isfinite(c)) throw Error("assignment: every cost must be finite");
  if (rows == 0 || cols == 0) return std::vector<int>(rows, -1);
  if (rows <= cols) return hungarian(rows, cols, [&](int r, int c) { return cost[r * cols + c]; });
  // More rows than columns: solve the transpose, then invert it.
  const auto row_of_col = hungarian(cols, rows, [&](int c, int r) { return cost[r * cols + c]; });
  std::vector<int> col_of_row(rows, -1);
  for (int c = 0; c < cols; ++c) col_of_row[row_of_col[c]] = c;
  return col_of_row;
}

std::vector<std::pair<int, int>> max_matching_min_cost(const std::vector<double>& cost, int rows,
                                                       int cols, double max_cost) {
  check_shape(cost, rows, cols);
  std::vector<std::pair<int, int>> pairs;
  if (rows == 0 || cols == 0) return pairs;
  // A forbidden pair costs more than any set of allowed pairs: every allowed pair saved is worth
  // more than all allowed costs together, so the optimum has the most allowed pairs first.
  auto allowed = [&](double c) { return std::isfinite(c) && c <= max_cost; };
  double lo = 0, hi = 0;
  bool any = false;
  for (double c : cost)
    if (allowed(c)) lo = any ? std::min(lo, c) : c, hi = any ? std::max(hi, c) : c, any = true;
  if (!any) return pairs;
  const double forbidden = (hi - lo + 1.0) * (std::min(rows, cols) + 1.0);
  std::vector<double> shifted(cost.size());
  for (size_t k = 0; k < cost.size(); ++k) shifted[k] = allowed(cost[k]) ? cost[k] - lo : forbidden;
  const auto col_of_row = min_cost_assignment(shifted, rows, cols);
  for (int r = 0; r < rows; ++r) {
    const int c = col_of_row[r];
    if (c >= 0 && allowed(cost[static_cast<size_t>(r) * cols + c])) pairs.emplace_back(r, c);
  }
  return pairs;
}

}  // namespace toi
