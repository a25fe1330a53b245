#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "flexmap/core/error.h"
#include "flexmap/training/hungarian.h"
#include "support/catch.h"

using flexmap::training::assignment_cost;
using flexmap::training::linear_sum_assignment;

namespace {

// Minimum total cost over every assignment of min(rows, cols) pairs, by exhaustive search.
double brute_force(const std::vector<double>& cost, int64_t rows, int64_t cols) {
  if (rows > cols) {  // the optimum is the same on the transposed matrix
    std::vector<double> t(cost.size());
    for (int64_t r = 0; r < rows; ++r)
      for (int64_t c = 0; c < cols; ++c) t[c * rows + r] = cost[r * cols + c];
    return brute_force(t, cols, rows);
  }
  double best = std::numeric_limits<double>::infinity();
  std::vector<char> used(cols, 0);
  std::function<void(int64_t, double)> dfs = [&](int64_t r, double sum) {
    if (r == rows) {
      best = std::min(best, sum);
      return;
    }
    for (int64_t c = 0; c < cols; ++c) {
      if (used[c]) continue;
      used[c] = 1;
      dfs(r + 1, sum + cost[r * cols + c]);
      used[c] = 0;
    }
  };
  dfs(0, 0.0);
  return rows == 0 ? 0.0 : best;
}

// Exactly min(rows, cols) rows assigned, columns in range and used at most once.
bool valid_assignment(const std::vector<int64_t>& a, int64_t rows, int64_t cols) {
  if (static_cast<int64_t>(a.size()) != rows) return false;
  std::set<int64_t> seen;
  int64_t assigned = 0;
  for (const auto c : a) {
    if (c == -1) continue;
    if (c < 0 || c >= cols || !seen.insert(c).second) return false;
    ++assigned;
  }
  return assigned == std::min(rows, cols);
}

}  // namespace

TEST_CASE("linear_sum_assignment matches brute force on every shape up to 7x7", "[training][hungarian]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-5.0, 5.0);
  int checked = 0;
  for (int64_t rows = 0; rows <= 7; ++rows)
    for (int64_t cols = 0; cols <= 7; ++cols)
      for (int seed = 0; seed < 25; ++seed) {
        std::vector<double> cost(rows * cols);
        for (auto& c : cost) c = uni(rng);
        const auto a = linear_sum_assignment(cost, rows, cols);
        INFO(rows << "x" << cols << " seed " << seed);
        REQUIRE(valid_assignment(a, rows, cols));
        CHECK(std::abs(assignment_cost(cost, cols, a) - brute_force(cost, rows, cols)) <= 1e-9);
        ++checked;
      }
  CHECK(checked == 64 * 25);
}

TEST_CASE("linear_sum_assignment with integer costs and many equal optima", "[training][hungarian]") {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> small(0, 2);
  for (int64_t rows = 1; rows <= 7; ++rows)
    for (int64_t cols = 1; cols <= 7; ++cols)
      for (int seed = 0; seed < 10; ++seed) {
        std::vector<double> cost(rows * cols);
        for (auto& c : cost) c = small(rng);
        const auto a = linear_sum_assignment(cost, rows, cols);
        INFO(rows << "x" << cols << " seed " << seed);
        REQUIRE(valid_assignment(a, rows, cols));
        CHECK(std::abs(assignment_cost(cost, cols, a) - brute_force(cost, rows, cols)) <= 1e-9);
      }
}

TEST_CASE("linear_sum_assignment degenerate inputs", "[training][hungarian]") {
  SECTION("all ties") {
    const std::vector<double> cost(5 * 3, 1.5);
    const auto a = linear_sum_assignment(cost, 5, 3);
    REQUIRE(valid_assignment(a, 5, 3));
    CHECK(std::abs(assignment_cost(cost, 3, a) - 4.5) <= 1e-12);
  }
  SECTION("zero GT (cols = 0)") {
    const auto a = linear_sum_assignment({}, 4, 0);
    CHECK(a == std::vector<int64_t>(4, -1));
  }
  SECTION("zero queries (rows = 0)") { CHECK(linear_sum_assignment({}, 0, 3).empty()); }
  SECTION("more GT than queries: every query assigned, to the cheap columns") {
    // Row 0 prefers column 3, row 1 column 0.
    const std::vector<double> cost = {9, 9, 9, 1, 9,  //
                                      2, 9, 9, 9, 9};
    const auto a = linear_sum_assignment(cost, 2, 5);
    CHECK(a == std::vector<int64_t>{3, 0});
  }
  SECTION("more queries than GT: the cheapest rows take the columns") {
    const std::vector<double> cost = {5, 5,  //
                                      0, 3,  //
                                      4, 1,  //
                                      5, 5};
    const auto a = linear_sum_assignment(cost, 4, 2);
    CHECK(a == std::vector<int64_t>{-1, 0, 1, -1});
  }
  SECTION("a greedy choice is not optimal") {
    const std::vector<double> cost = {1, 2,  //
                                      2, 100};
    CHECK(linear_sum_assignment(cost, 2, 2) == std::vector<int64_t>{1, 0});
  }
}

TEST_CASE("linear_sum_assignment rejects non-finite costs and bad sizes", "[training][hungarian]") {
  std::vector<double> cost = {0, 1, 2, 3};
  cost[2] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(linear_sum_assignment(cost, 2, 2, "tok/CAM_FRONT"),
                    Catch::Contains("tok/CAM_FRONT") && Catch::Contains("non-finite"));
  cost[2] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(linear_sum_assignment(cost, 2, 2), flexmap::Error);
  CHECK_THROWS_AS(linear_sum_assignment({1, 2, 3}, 2, 2), flexmap::Error);
}

TEST_CASE("linear_sum_assignment on a matcher-sized matrix", "[training][hungarian]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(0.0, 10.0);
  const int64_t rows = 100, cols = 40;
  std::vector<double> cost(rows * cols);
  for (auto& c : cost) c = uni(rng);
  const auto a = linear_sum_assignment(cost, rows, cols);
  REQUIRE(valid_assignment(a, rows, cols));
  // Optimality: no improving swap of one assigned row with another row's column or a free row.
  const double total = assignment_cost(cost, cols, a);
  int improving = 0;
  for (int64_t r1 = 0; r1 < rows; ++r1)
    for (int64_t r2 = 0; r2 < rows; ++r2) {
      if (a[r1] < 0 || r1 == r2) continue;
      auto b = a;
      std::swap(b[r1], b[r2]);
      if (assignment_cost(cost, cols, b) < total - 1e-9) ++improving;
    }
  CHECK(improving == 0);
}
