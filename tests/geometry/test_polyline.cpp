#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/polyline.h"
#include "support/catch.h"

using namespace flexmap::geometry;

namespace {
constexpr double kTol = 1e-12;
}

TEST_CASE("length closure area and orientation", "[geometry][polyline]") {
  const Polyline l{{0, 0}, {3, 0}, {3, 4}};
  CHECK(polyline_length(l) == Approx(7).margin(kTol));
  CHECK_FALSE(is_closed(l));
  const Polyline square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // counter-clockwise, open form
  CHECK(signed_area(square) == Approx(1).margin(kTol));
  CHECK(signed_area(close_ring(square)) == Approx(1).margin(kTol));
  CHECK(signed_area(reversed(square)) == Approx(-1).margin(kTol));
  CHECK(close_ring(square).size() == 5);
  CHECK(is_closed(close_ring(square)));
  CHECK(close_ring(close_ring(square)).size() == 5);
}

TEST_CASE("remove_duplicates keeps the ring closure", "[geometry][polyline]") {
  const Polyline p{{0, 0}, {0, 0}, {1, 0}, {1, 1e-12}, {1, 1}, {0, 0}};
  const Polyline d = remove_duplicates(p, 1e-9);
  REQUIRE(d.size() == 4);
  CHECK(d.front() == d.back());
  CHECK((d[1] - Eigen::Vector2d(1, 0)).norm() < kTol);
}

TEST_CASE("open polylines are resampled at equal arc length", "[geometry][polyline]") {
  // A 7 m L-shape to 8 points: one point every metre, corners included.
  const Polyline l{{0, 0}, {3, 0}, {3, 4}};
  const Polyline r = resample_by_length(l, 8);
  REQUIRE(r.size() == 8);
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector2d expected = k <= 3 ? Eigen::Vector2d(k, 0) : Eigen::Vector2d(3, k - 3);
    CHECK((r[k] - expected).norm() < 1e-12);
  }
  // 20 points on a straight 19 m line: spacing 1 m; the end point is exact.
  const Polyline s = resample_by_length({{0, 0}, {19, 0}}, 20);
  for (size_t k = 1; k < s.size(); ++k) CHECK((s[k] - s[k - 1]).norm() == Approx(1.0).margin(1e-12));
  CHECK(s.back() == Eigen::Vector2d(19, 0));
}

TEST_CASE("rings are resampled over the closed loop with the first point repeated last", "[geometry][polyline]") {
  const Polyline square{{0, 0}, {2, 0}, {2, 2}, {0, 2}};  // perimeter 8
  // 5 points: the 4 corners and the first again.
  const Polyline r5 = resample_ring(square, 5);
  REQUIRE(r5.size() == 5);
  for (int k = 0; k < 4; ++k) CHECK((r5[k] - square[k]).norm() < kTol);
  CHECK((r5[4] - square[0]).norm() < kTol);
  // 9 points: corners and edge midpoints, spacing 1 m; the closed input gives the same result.
  const Polyline r9 = resample_ring(close_ring(square), 9);
  REQUIRE(r9.size() == 9);
  CHECK((r9[1] - Eigen::Vector2d(1, 0)).norm() < kTol);
  CHECK((r9[7] - Eigen::Vector2d(0, 1)).norm() < kTol);
  for (size_t k = 1; k < r9.size(); ++k) CHECK((r9[k] - r9[k - 1]).norm() == Approx(1.0).margin(1e-12));
  CHECK(r9.front() == r9.back());
}

TEST_CASE("bad polylines throw flexmap::Error", "[geometry][polyline]") {
  CHECK_THROWS_AS(resample_by_length({{0, 0}, {1, 0}}, 1), flexmap::Error);
  CHECK_THROWS_AS(resample_by_length({{0, 0}}, 5), flexmap::Error);
  CHECK_THROWS_AS(resample_by_length({{1, 1}, {1, 1}}, 5), flexmap::Error);  // zero length
  CHECK_THROWS_AS(resample_by_length({{0, 0}, {NAN, 1}}, 5), flexmap::Error);
  CHECK_THROWS_AS(resample_ring({{0, 0}, {1, 0}, {0, 0}}, 5), flexmap::Error);  // 2 distinct vertices
  CHECK_THROWS_WITH(check_polyline({}, "divider 3"), Catch::Contains("divider 3"));
}

TEST_CASE("transform_points rotates every point", "[geometry][polyline]") {
  Eigen::Matrix2d m;
  m << 0, -1, 1, 0;  // +90 deg
  const Polyline r = transform_points({{1, 0}, {0, 2}}, m);
  CHECK((r[0] - Eigen::Vector2d(0, 1)).norm() < kTol);
  CHECK((r[1] - Eigen::Vector2d(-2, 0)).norm() < kTol);
}

TEST_CASE("fold-backs are taken out of lines and rings", "[geometry][polyline]") {
  // A line that runs out 0.05 m along its way and back (a seam's excursion), with a repeated point.
  const Polyline spike{{0, 0}, {1, 0}, {1.05, 1e-12}, {1, 0}, {2, 0}};
  const Polyline clean = remove_fold_backs(spike);
  REQUIRE(clean.size() == 3);
  CHECK((clean[1] - Eigen::Vector2d(1, 0)).norm() < 1e-12);
  CHECK(clean.back() == Eigen::Vector2d(2, 0));
  // Nested: out to x = 3 in three steps and back to x = 0.5 in two, then on: 0 -> 0.5 -> on.
  const Polyline nested{{0, 0}, {1, 0}, {2, 1e-13}, {3, 0}, {1.5, -1e-13}, {0.5, 0}, {0.5, 4}};
  const Polyline n2 = remove_fold_backs(nested);
  REQUIRE(n2.size() == 3);
  CHECK(n2[1] == Eigen::Vector2d(0.5, 0));
  CHECK(n2[2] == Eigen::Vector2d(0.5, 4));
  // Back past the start: 0 -> 2 -> -1 is the line 0 -> -1.
  const Polyline past = remove_fold_backs({{0, 0}, {2, 0}, {-1, 1e-13}});
  REQUIRE(past.size() == 2);
  CHECK(past[1] == Eigen::Vector2d(-1, 1e-13));
  // A sharp but real corner (0.02 m wide after 10 m) stays.
  const Polyline corner{{0, 0}, {10, 0}, {0, 0.02}};
  CHECK(remove_fold_backs(corner).size() == 3);
  // A ring whose spike sits at its start vertex: the start moves, the ring stays closed.
  const Polyline ring{{0, 0}, {-0.05, 1e-12}, {0, 0}, {4, 0}, {4, 3}, {0, 3}, {0, 0}};
  const Polyline r = remove_fold_backs(ring);
  REQUIRE(r.size() == 5);
  CHECK(is_closed(r));
  CHECK(std::abs(signed_area(r)) == Approx(12).margin(1e-9));
  for (size_t i = 1; i < r.size(); ++i) CHECK((r[i] - r[i - 1]).norm() > 1);
  // A sliver ring (a seam's gap) folds down to nothing.
  const Polyline sliver{{0, 0}, {5, 1e-12}, {10, 0}, {5, -1e-12}, {0, 0}};
  CHECK(remove_fold_backs(sliver).size() < 4);
  CHECK(is_zero_width_ring(sliver));
  CHECK(is_zero_width_ring({{0, 0}, {10, 0}, {10, 0.0005}, {0, 0.0005}}));    // 0.5 mm wide
  CHECK_FALSE(is_zero_width_ring({{0, 0}, {10, 0}, {10, 0.01}, {0, 0.01}}));  // 1 cm wide
}
