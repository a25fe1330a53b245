#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_ops.h"
#include "support/catch.h"

using namespace flexmap::geometry;

namespace {
constexpr double kTol = 1e-9;

double area_of(const GeosContext& ctx, const GEOSGeometry* g) {
  double a = 0;
  ctx.check_status(GEOSArea_r(ctx.handle(), g, &a), "Area");
  return a;
}
}  // namespace

TEST_CASE("Polyline and Polygon round-trip through GEOS", "[geometry][geos]") {
  GeosContext ctx;
  const Polyline line{{0, 0}, {1.5, 2}, {3, -1}};
  CHECK(to_polyline(ctx, make_line(ctx, line).get()) == line);
  // A 10 x 10 square with a 2 x 2 hole: area 96; rings come back closed.
  const Polygon poly{{{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {{{4, 4}, {6, 4}, {6, 6}, {4, 6}}}};
  const GeomPtr g = make_polygon(ctx, poly);
  CHECK(area_of(ctx, g.get()) == Approx(96).margin(kTol));
  const std::vector<Polygon> back = extract_polygons(ctx, g.get());
  REQUIRE(back.size() == 1);
  CHECK(back[0].exterior.size() == 5);
  REQUIRE(back[0].holes.size() == 1);
  CHECK(std::abs(signed_area(back[0].holes[0])) == Approx(4).margin(kTol));
  CHECK(area_of(ctx, make_box(ctx, -1, -2, 3, 4).get()) == Approx(24).margin(kTol));
}

TEST_CASE("clip_line keeps direction and rejoins a ring cut at its start vertex", "[geometry][geos]") {
  GeosContext ctx;
  const GeomPtr left_half = make_box(ctx, -1, -1, 5, 11);
  // Open line crossing the box edge x = 5 twice: two pieces, each in the line's direction.
  const std::vector<Polyline> pieces = clip_line(ctx, {{10, 0}, {-10, 0}, {-10, 5}, {10, 5}}, left_half.get());
  REQUIRE(pieces.size() == 2);
  double total = 0;
  for (const Polyline& p : pieces) {
    total += polyline_length(p);
    CHECK(p.size() == 2);
  }
  CHECK(total == Approx(6 + 6).margin(kTol));  // x in [-1, 5] on y = 0 and on y = 5
  // Closed ring starting inside the box: GEOS splits at the start vertex; the pieces are merged
  // into one line (5,10) -> (0,10) -> (0,0) -> (5,0) of length 20.
  const std::vector<Polyline> ring = clip_line(ctx, {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 0}}, left_half.get());
  REQUIRE(ring.size() == 1);
  CHECK(polyline_length(ring[0]) == Approx(20).margin(kTol));
  CHECK((ring[0].front() - Eigen::Vector2d(5, 10)).norm() < kTol);
  CHECK((ring[0].back() - Eigen::Vector2d(5, 0)).norm() < kTol);
  // A line wholly outside gives nothing; one touching the box at a point too.
  CHECK(clip_line(ctx, {{20, 0}, {30, 0}}, left_half.get()).empty());
  CHECK(clip_line(ctx, {{5, 20}, {5, 11}, {8, 20}}, left_half.get()).empty());
}

TEST_CASE("clip_area keeps the visible part of a polygon closed", "[geometry][geos]") {
  GeosContext ctx;
  const GeomPtr box = make_box(ctx, 0, 0, 5, 5);
  const std::vector<Polyline> rings = clip_area(ctx, Polygon{{{3, 1}, {8, 1}, {8, 3}, {3, 3}}, {}}, box.get());
  REQUIRE(rings.size() == 1);
  CHECK(is_closed(rings[0]));
  CHECK(std::abs(signed_area(rings[0])) == Approx(4).margin(kTol));  // [3, 5] x [1, 3]
  CHECK(polyline_length(rings[0]) == Approx(8).margin(kTol));
  // A self-intersecting bow tie is repaired (two triangles of area 1 each) before clipping.
  const Polygon bowtie{{{0, 0}, {2, 2}, {2, 0}, {0, 2}}, {}};
  const GeomPtr big = make_box(ctx, -10, -10, 10, 10);
  double area = 0;
  for (const Polyline& r : clip_area(ctx, bowtie, big.get())) area += std::abs(signed_area(r));
  CHECK(area == Approx(2).margin(kTol));
}

TEST_CASE("union_polygons merges overlaps and keeps holes", "[geometry][geos]") {
  GeosContext ctx;
  const Polygon a{{{0, 0}, {4, 0}, {4, 4}, {0, 4}}, {}};
  const Polygon b{{{2, 2}, {6, 2}, {6, 6}, {2, 6}}, {}};
  const Polygon c{{{10, 0}, {11, 0}, {11, 1}, {10, 1}}, {}};
  const std::vector<Polygon> u = union_polygons(ctx, {a, b, c});
  REQUIRE(u.size() == 2);
  double area = 0;
  for (const Polygon& p : u) area += std::abs(signed_area(p.exterior));
  CHECK(area == Approx(16 + 16 - 4 + 1).margin(kTol));
  // Four bars around an empty square: one polygon with one hole.
  const std::vector<Polygon> ring = union_polygons(
      ctx, {Polygon{{{0, 0}, {5, 0}, {5, 1}, {0, 1}}, {}}, Polygon{{{4, 0}, {5, 0}, {5, 5}, {4, 5}}, {}},
            Polygon{{{0, 4}, {5, 4}, {5, 5}, {0, 5}}, {}}, Polygon{{{0, 0}, {1, 0}, {1, 5}, {0, 5}}, {}}});
  REQUIRE(ring.size() == 1);
  REQUIRE(ring[0].holes.size() == 1);
  CHECK(std::abs(signed_area(ring[0].holes[0])) == Approx(9).margin(kTol));
  CHECK(union_polygons(ctx, {}).empty());
}

TEST_CASE("bad geometry input throws flexmap::Error", "[geometry][geos]") {
  GeosContext ctx;
  CHECK_THROWS_AS(make_line(ctx, {{0, 0}}), flexmap::Error);
  CHECK_THROWS_AS(make_line(ctx, {{0, 0}, {INFINITY, 0}}), flexmap::Error);
  CHECK_THROWS_AS(make_polygon(ctx, Polygon{{{0, 0}, {1, 0}, {0, 0}}, {}}), flexmap::Error);
  CHECK_THROWS_AS(make_box(ctx, 1, 0, 1, 2), flexmap::Error);
}
