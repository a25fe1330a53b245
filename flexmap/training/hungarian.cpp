#include "flexmap/training/hungarian.h"

#include <cmath>
#include <limits>

#include "flexmap/core/error.h"

namespace flexmap::training {

namespace {

// The e-maxx formulation for n <= m (1-based internally): rows are added one at a time, each by a
// Dijkstra-like search for the shortest augmenting path in reduced costs a[i][j] - u[i] - v[j].
// `at(i, j)` returns the cost of row i, column j (0-based). Returns [n] the column of each row.
template <class At> std::vector<int64_t> solve(int64_t n, int64_t m, At at) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int64_t> p(m + 1, 0), way(m + 1, 0);  // p[j]: row (1-based) holding column j, 0 = free
  std::vector<char> used(m + 1);
  for (int64_t i = 1; i <= n; ++i) {
    p[0] = i;
    int64_t j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int64_t i0 = p[j0];
      double delta = inf;
      int64_t j1 = 0;
      for (int64_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = at(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      if (j1 == 0) throw runtime_error("", "assignment: no augmenting path (cost overflow)");
      for (int64_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // flip the augmenting path
      const int64_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int64_t> col_of_row(n, -1);
  for (int64_t j = 1; j <= m; ++j)
    if (p[j] != 0) col_of_row[p[j] - 1] = j - 1;
  return col_of_row;
}

}  // namespace

std::vector<int64_t> linear_sum_assignment(const std::vector<double>& cost, int64_t rows, int64_t cols,
                                           const std::string& context) {
  if (rows < 0 || cols < 0 || static_cast<int64_t>(cost.size()) != rows * cols)
    throw runtime_error(context, "assignment: cost has " + std::to_string(cost.size()) + " entries, expected " +
                                     std::to_string(rows) + " x " + std::to_string(cols));
  for (size_t k = 0; k < cost.size(); ++k)
    if (!std::isfinite(cost[k]))
      throw runtime_error(context, "assignment: non-finite cost at row " + std::to_string(k / cols) + ", column " +
                                       std::to_string(k % cols));
  std::vector<int64_t> result(rows, -1);
  if (rows == 0 || cols == 0) return result;
  try {
    if (rows <= cols) return solve(rows, cols, [&](int64_t r, int64_t c) { return cost[r * cols + c]; });
    // More rows than columns: assign every column to a row on the transposed matrix.
    const auto row_of_col = solve(cols, rows, [&](int64_t c, int64_t r) { return cost[r * cols + c]; });
    for (int64_t c = 0; c < cols; ++c) result[row_of_col[c]] = c;
    return result;
  } catch (const Error& e) {
    throw context.empty() ? e : e.with_context(context);
  }
}

double assignment_cost(const std::vector<double>& cost, int64_t cols, const std::vector<int64_t>& assignment) {
  double total = 0.0;
  for (size_t r = 0; r < assignment.size(); ++r)
    if (assignment[r] >= 0) total += cost[r * cols + assignment[r]];
  return total;
}

}  // namespace flexmap::training
