#pragma once
// Minimum-cost assignment of a rectangular cost matrix (the Hungarian / Kuhn-Munkres algorithm with
// row and column potentials, shortest augmenting paths as in Jonker-Volgenant): O(n^2 m) for
// n = min(rows, cols), m = max(rows, cols). Used by the matcher on [queries, GT] costs.
#include <cstdint>
#include <string>
#include <vector>

namespace flexmap::training {

// cost: rows x cols, row-major (cost[r * cols + c]). Returns [rows]: the column assigned to each row,
// or -1; exactly min(rows, cols) rows are assigned, no column twice, and the total cost is minimal.
// Ties are broken deterministically. Throws flexmap::Error (kRuntime, prefixed with `context`) when
// cost.size() != rows * cols or a cost is not finite.
std::vector<int64_t> linear_sum_assignment(const std::vector<double>& cost, int64_t rows, int64_t cols,
                                           const std::string& context = "");

// Sum of cost[r, assignment[r]] over the assigned rows.
double assignment_cost(const std::vector<double>& cost, int64_t cols, const std::vector<int64_t>& assignment);

}  // namespace flexmap::training
