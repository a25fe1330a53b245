#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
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
  // One piece: (60, 5) -> (-10, 5) -> (-10, -5) -> (60, -5) in some rotation; 70 + 10 + 70 m.
  REQUIRE(boundaries.size() == 1);
  const Polyline& b = boundaries[0].points;
  CHECK(polyline_length(b) == Approx(150).margin(kTol));
  CHECK(std::abs(b.front().x() - 60) < kTol);
  CHECK(std::abs(b.back().x() - 60) < kTol);
  // No segment runs along the cut x = 60.
  for (size_t i = 1; i < b.size(); ++i) {
    CHECK_FALSE((std::abs(b[i].x() - 60) < kTol && std::abs(b[i - 1].x() - 60) < kTol));
  }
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
