#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/geos_ops.h"
#include "flexmap/geometry/map_elements.h"
#include "support/catch.h"

using namespace flexmap::geometry;

namespace {
constexpr double kTol = 1e-9;

std::vector<MapElement> of_class(const std::vector<MapElement>& all, int cls) {
  std::vector<MapElement> out;
  for (const auto& e : all)
    if (e.cls == cls) out.push_back(e);
  return out;
}

// Ego at global (100, 50), heading +90 deg (global +y): ego x = global +y, ego y = global -x.
const Rigid3 kPose = Rigid3::from_yaw(M_PI / 2, Eigen::Vector3d(100, 50, 0));

Polyline to_global(const Polyline& ego) {
  Polyline out;
  for (const auto& p : ego) out.emplace_back(100 - p.y(), 50 + p.x());
  return out;
}
}  // namespace

TEST_CASE("global -> ego uses the ego position and yaw", "[geometry][map]") {
  CHECK((global_to_ego_2d({100, 60}, kPose) - Eigen::Vector2d(10, 0)).norm() < kTol);  // 10 m ahead
  CHECK((global_to_ego_2d({95, 50}, kPose) - Eigen::Vector2d(0, 5)).norm() < kTol);    // 5 m left
  CHECK(class_name(kBoundary) == std::string("boundary"));
  CHECK_THROWS_AS(class_name(7), flexmap::Error);
}

TEST_CASE("step 1: dividers are clipped to the 120 m patch as lines", "[geometry][map]") {
  MapLayers layers;
  layers.dividers.push_back(to_global({{-100, 3}, {100, 3}}));  // crosses the whole patch
  layers.dividers.push_back(to_global({{10, -5}, {10, 5}}));    // inside
  layers.dividers.push_back(to_global({{500, 0}, {600, 0}}));   // far away
  const std::vector<MapElement> out = build_patch_elements(layers, kPose, 120.0);
  const auto dividers = of_class(out, kDivider);
  REQUIRE(dividers.size() == 2);
  CHECK(dividers[0].source == 0);
  CHECK((dividers[0].points.front() - Eigen::Vector2d(-60, 3)).norm() < kTol);
  CHECK((dividers[0].points.back() - Eigen::Vector2d(60, 3)).norm() < kTol);
  CHECK_FALSE(dividers[0].area);
  CHECK(dividers[1].source == 1);
  CHECK(polyline_length(dividers[1].points) == Approx(10).margin(kTol));
}

TEST_CASE("step 1: overlapping crossings are unioned and a crossing cut by the patch stays closed", "[geometry][map]") {
  MapLayers layers;
  layers.crossings.push_back({to_global({{10, 0}, {14, 0}, {14, 4}, {10, 4}}), {}});
  layers.crossings.push_back({to_global({{12, 2}, {16, 2}, {16, 6}, {12, 6}}), {}});
  layers.crossings.push_back({to_global({{55, -2}, {70, -2}, {70, 2}, {55, 2}}), {}});  // cut at x = 60
  const auto crossings = of_class(build_patch_elements(layers, kPose, 120.0), kPedCrossing);
  REQUIRE(crossings.size() == 2);
  std::vector<double> areas;
  for (const auto& c : crossings) {
    CHECK(c.area);
    CHECK(is_closed(c.points));
    CHECK(signed_area(c.points) < 0);  // clockwise, as MapTR
    areas.push_back(-signed_area(c.points));
  }
  std::sort(areas.begin(), areas.end());
  CHECK(areas[0] == Approx(5 * 4).margin(kTol));        // [55, 60] x [-2, 2]
  CHECK(areas[1] == Approx(16 + 16 - 4).margin(kTol));  // the union of the two squares
}

TEST_CASE("step 1: boundaries are the rings of the road union with a hole", "[geometry][map]") {
  MapLayers layers;
  // A 40 x 40 road block with a 10 x 10 hole (an island), all inside the patch.
  layers.road_surfaces.push_back(
      {to_global({{-20, -20}, {20, -20}, {20, 20}, {-20, 20}}), {to_global({{-5, -5}, {5, -5}, {5, 5}, {-5, 5}})}});
  const auto boundaries = of_class(build_patch_elements(layers, kPose, 120.0), kBoundary);
  REQUIRE(boundaries.size() == 2);
  const MapElement& outer = std::abs(signed_area(boundaries[0].points)) > 200 ? boundaries[0] : boundaries[1];
  const MapElement& hole = &outer == &boundaries[0] ? boundaries[1] : boundaries[0];
  CHECK(is_closed(outer.points));
  CHECK(is_closed(hole.points));
  CHECK_FALSE(outer.area);  // clipped as lines
  CHECK(polyline_length(outer.points) == Approx(160).margin(kTol));
  CHECK(polyline_length(hole.points) == Approx(40).margin(kTol));
  CHECK(signed_area(outer.points) == Approx(-1600).margin(kTol));  // exterior clockwise
  CHECK(signed_area(hole.points) == Approx(100).margin(kTol));     // hole counter-clockwise
}

TEST_CASE("step 1: the patch edge never becomes a boundary", "[geometry][map]") {
  MapLayers layers;
  // Two overlapping road polygons forming one road x in [-10, 100], y in [-5, 5] (ego frame).
  layers.road_surfaces.push_back({to_global({{-10, -5}, {40, -5}, {40, 5}, {-10, 5}}), {}});
  layers.road_surfaces.push_back({to_global({{30, -5}, {100, -5}, {100, 5}, {30, 5}}), {}});
  const auto boundaries = of_class(build_patch_elements(layers, kPose, 120.0), kBoundary);
  // One piece: (59.8, 5) -> (-10, 5) -> (-10, -5) -> (59.8, -5): the rings are cut at
  // kBoundaryInset inside the patch (MapTR's local_patch); 69.8 + 10 + 69.8 m.
  REQUIRE(boundaries.size() == 1);
  const Polyline& b = boundaries[0].points;
  const double edge = 60 - kBoundaryInset;
  CHECK(polyline_length(b) == Approx(2 * (edge + 10) + 10).margin(1e-9));
  CHECK(std::abs(b.front().x() - edge) < 1e-9);
  CHECK(std::abs(b.back().x() - edge) < 1e-9);
  // No segment runs along the cut.
  for (size_t i = 1; i < b.size(); ++i) {
    CHECK_FALSE((std::abs(b[i].x() - edge) < 1e-9 && std::abs(b[i - 1].x() - edge) < 1e-9));
  }
}

TEST_CASE("step 1: crossings that enclose a hole give the hole as a crossing too (MapTR)", "[geometry][map]") {
  // Four crossings around a junction, overlapping at the corners: their union is a frame
  // [10, 30] x [-10, 10] with the hole [14, 26] x [-6, 6].
  MapLayers layers;
  layers.crossings.push_back({to_global({{10, -10}, {30, -10}, {30, -6}, {10, -6}}), {}});
  layers.crossings.push_back({to_global({{10, 6}, {30, 6}, {30, 10}, {10, 10}}), {}});
  layers.crossings.push_back({to_global({{10, -10}, {14, -10}, {14, 10}, {10, 10}}), {}});
  layers.crossings.push_back({to_global({{26, -10}, {30, -10}, {30, 10}, {26, 10}}), {}});
  const auto crossings = of_class(build_patch_elements(layers, kPose, 120.0), kPedCrossing);
  REQUIRE(crossings.size() == 2);
  CHECK(crossings[0].area);
  CHECK(crossings[1].area);
  CHECK(signed_area(crossings[0].points) == Approx(-400).margin(1e-9));  // exterior, clockwise
  CHECK(signed_area(crossings[1].points) == Approx(144).margin(1e-9));   // hole, counter-clockwise
  CHECK(polyline_length(crossings[1].points) == Approx(48).margin(1e-9));
}

TEST_CASE("step 1: road polygons meeting along seams leave no zero-width artefacts", "[geometry][map]") {
  // Two road segments side by side, x in [-10, 0] and [0, 10], y in [-6, 6], whose shared edge is
  // off by 1e-12 m in two places, as real maps' seams are: a gap open at the kerb for 0.05 m and a
  // closed gap 2 m long. A lane covers the lower half exactly.
  constexpr double e = 1e-12;
  const Polygon a{{{-10, -6}, {0, -6}, {0, 6}, {-10, 6}}, {}};
  const Polygon b{{{0, -6}, {10, -6}, {10, 6}, {e, 6}, {0, 5.95}, {0, 1}, {e, 0}, {0, -1}}, {}};
  // GEOS's union alone leaves both artefacts: the kerb folds back 0.05 m into the seam, and the
  // closed gap is a sliver hole.
  const std::vector<Polygon> raw = union_polygons(thread_geos_context(), {a, b});
  REQUIRE(raw.size() == 1);
  REQUIRE(raw[0].holes.size() == 1);
  CHECK(is_zero_width_ring(raw[0].holes[0]));
  CHECK(remove_fold_backs(raw[0].exterior).size() < raw[0].exterior.size());
  MapLayers layers;
  layers.road_surfaces.push_back({to_global(a.exterior), {}});
  layers.road_surfaces.push_back({to_global(b.exterior), {}});
  layers.lanes.push_back({to_global({{-10, -6}, {10, -6}, {10, 0}, {-10, 0}}), {}});
  const auto boundaries = of_class(build_patch_elements(layers, kPose, 120.0), kBoundary);
  // One loop around the road, 2 * (20 + 12) m, with nothing turning back on itself.
  REQUIRE(boundaries.size() == 1);
  const Polyline& loop = boundaries[0].points;
  CHECK(is_closed(loop));
  CHECK(polyline_length(loop) == Approx(64).margin(1e-6));
  CHECK(signed_area(loop) == Approx(-240).margin(1e-6));
  CHECK(remove_fold_backs(loop).size() == loop.size());
  for (size_t i = 1; i < loop.size(); ++i) CHECK((loop[i] - loop[i - 1]).norm() > kZeroWidth);
}

TEST_CASE("step 1: bad input throws flexmap::Error with context", "[geometry][map]") {
  MapLayers layers;
  layers.dividers.push_back({{0, 0}, {NAN, 1}});
  CHECK_THROWS_WITH(build_patch_elements(layers, kPose, 120.0, "sample tok"),
                    Catch::Contains("sample tok") && Catch::Contains("divider 0"));
  layers.dividers.clear();
  layers.crossings.push_back({{{0, 0}, {1, 1}}, {}});
  CHECK_THROWS_AS(build_patch_elements(layers, kPose, 120.0), flexmap::Error);
  CHECK_THROWS_AS(build_patch_elements(MapLayers{}, kPose, 0.0), flexmap::Error);
}
