#include <cmath>
#include <random>

#include "flexmap/evaluation/chamfer.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {
// Brute-force double-precision reference.
double reference_cd(const geometry::Polyline& a, const geometry::Polyline& b) {
  auto directed = [](const geometry::Polyline& p, const geometry::Polyline& q) {
    double sum = 0;
    for (const auto& x : p) {
      double best = 1e300;
      for (const auto& y : q) best = std::min(best, (x - y).norm());
      sum += best;
    }
    return sum / static_cast<double>(p.size());
  };
  return 0.5 * (directed(a, b) + directed(b, a));
}
}  // namespace

TEST_CASE("Chamfer distance of identical and parallel lines", "[evaluation][chamfer]") {
  const auto a = segment(0, 0, 10, 0);
  CHECK(chamfer_distance(make_point_set(a), make_point_set(a)) == Approx(0.0).margin(1e-6));
  // Parallel at 0.7 m: every nearest point is 0.7 m away.
  CHECK(chamfer_distance(make_point_set(a), make_point_set(shifted(a, 0, 0.7))) == Approx(0.7).margin(1e-5));
}

TEST_CASE("Chamfer distance matches a brute-force reference and is symmetric", "[evaluation][chamfer]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-30, 30);
  for (int k = 0; k < 20; ++k) {
    const auto a = segment(u(rng), u(rng), u(rng), u(rng), 37);
    const auto b = segment(u(rng), u(rng), u(rng), u(rng), 100);
    const double ref = reference_cd(a, b);
    CHECK(chamfer_distance(make_point_set(a), make_point_set(b)) == Approx(ref).margin(1e-4));
    CHECK(chamfer_distance(make_point_set(b), make_point_set(a)) == Approx(ref).margin(1e-4));
    // The box gap is a lower bound of CD (what the pruning relies on).
    CHECK(box_gap(make_point_set(a), make_point_set(b)) <= ref + 1e-6);
  }
  // Half-overlapping collinear segments: A = [0, 10], B = [5, 15] on the x axis; A's points in [0, 5)
  // are x - 5 away from B's start: reference computed exactly.
  const auto a = segment(0, 0, 10, 0), b = segment(5, 0, 15, 0);
  CHECK(chamfer_distance(make_point_set(a), make_point_set(b)) == Approx(reference_cd(a, b)).margin(1e-5));
}

TEST_CASE("box gap and the pruned Chamfer matrix", "[evaluation][chamfer]") {
  const auto p = make_point_set(segment(0, 0, 1, 1, 10));
  const auto q = make_point_set(segment(4, 5, 6, 7, 10));  // gap (3, 4) -> 5 m
  CHECK(box_gap(p, q) == Approx(5.0).margin(1e-6));
  CHECK(box_gap(p, p) == 0.0);
  const auto near = make_point_set(segment(0, 1.2, 1, 2.2, 10));
  const Eigen::MatrixXd m = chamfer_matrix({&p}, {&q, &near}, 1.5);
  REQUIRE(m.rows() == 1);
  REQUIRE(m.cols() == 2);
  CHECK(std::isinf(m(0, 0)));
  CHECK(m(0, 1) == Approx(chamfer_distance(p, near)).margin(1e-9));
  const Eigen::MatrixXd full = chamfer_matrix({&p}, {&q, &near});
  CHECK(full(0, 0) == Approx(chamfer_distance(p, q)).margin(1e-9));
}
