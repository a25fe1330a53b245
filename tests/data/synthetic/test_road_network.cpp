#include "flexmap/data/synthetic/road_network.h"
#include "flexmap/geometry/polyline.h"
#include "support/catch.h"
#include "support/synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;
using flexmap::testing::inside_ring;

namespace {

bool inside_any_surface(const RoadNetwork& net, const Eigen::Vector2d& p) {
  for (const auto& s : net.surfaces) {
    if (inside_ring(p, s.polygon.exterior)) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("road networks are a pure function of the seed", "[data][synthetic]") {
  const SyntheticWorldOptions o;
  const auto a = generate_road_network(o, 42, 300.0);
  const auto b = generate_road_network(o, 42, 300.0);
  const auto c = generate_road_network(o, 43, 300.0);
  REQUIRE(a.dividers.size() == b.dividers.size());
  REQUIRE(a.surfaces.size() == b.surfaces.size());
  REQUIRE(a.crossings.size() == b.crossings.size());
  for (size_t i = 0; i < a.dividers.size(); ++i) {
    REQUIRE(a.dividers[i].line.size() == b.dividers[i].line.size());
    for (size_t k = 0; k < a.dividers[i].line.size(); ++k) CHECK(a.dividers[i].line[k] == b.dividers[i].line[k]);
  }
  const bool same = a.roads[0].center.size() == c.roads[0].center.size() &&
                    (a.roads[0].center.back() - c.roads[0].center.back()).norm() < 1e-6;
  CHECK_FALSE(same);
}

TEST_CASE("road networks respect the lane range and put paint on the road", "[data][synthetic]") {
  SyntheticWorldOptions o;
  o.min_lanes(2).max_lanes(3).intersection_probability(1.0).crossing_probability(1.0);
  int intersections = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const auto net = generate_road_network(o, seed, 400.0);
    INFO("seed " << seed);
    CHECK(net.roads[0].length() >= 400.0);
    CHECK(net.min_corner.x() == Approx(100.0).margin(1e-6));
    CHECK(net.min_corner.y() == Approx(100.0).margin(1e-6));
    for (const auto& r : net.roads) {
      CHECK(r.lanes_left >= 2);
      CHECK(r.lanes_left <= 3);
      CHECK(r.lanes_right >= 2);
      CHECK(r.lanes_right <= 3);
      CHECK(r.lane_width >= o.lane_width()[0]);
      CHECK(r.lane_width <= o.lane_width()[1]);
    }
    for (const auto& s : net.surfaces) intersections += s.is_intersection ? 1 : 0;
    // Every divider vertex and every crossing (shrunk by 0.3 m) lies on a road surface.
    for (const auto& d : net.dividers) {
      CHECK(flexmap::geometry::polyline_length(d.line) >= 2.0 - 1e-9);
      for (size_t k = 0; k < d.line.size(); ++k) {
        INFO("divider of road " << d.road << " vertex " << k << "/" << d.line.size() << " at "
                                << d.line[k].transpose());
        // End points lie on a road's end edge: test them 0.1 m into the line.
        const size_t nb = k == 0 ? 1 : k + 1 == d.line.size() ? k - 1 : k;
        const Eigen::Vector2d q =
            nb == k ? d.line[k] : Eigen::Vector2d(d.line[k] + 0.1 * (d.line[nb] - d.line[k]).normalized());
        CHECK(inside_any_surface(net, q));
      }
    }
    for (const auto& c : net.crossings) {
      auto shrunk = c;
      shrunk.half_across -= 0.3;
      shrunk.half_along -= 0.3;
      for (const auto& p : shrunk.ring()) CHECK(inside_any_surface(net, p));
    }
    // A point 2 m beyond the main road's kerb (away from any side road) is off the road.
    const auto& m = net.roads[0];
    int off_road = 0, probes = 0;
    for (double s = 5; s < m.length() - 5; s += 37) {
      ++probes;
      off_road += inside_any_surface(net, m.point(s, m.left_width() + 2.0)) ? 0 : 1;
    }
    CHECK(off_road >= probes / 2);
    const auto layers = to_map_layers(net);
    CHECK(layers.dividers.size() == net.dividers.size());
    CHECK(layers.crossings.size() == net.crossings.size());
    CHECK(layers.road_surfaces.size() == net.surfaces.size());
  }
  CHECK(intersections > 0);
}

TEST_CASE("switching intersections and crossings off removes them", "[data][synthetic]") {
  SyntheticWorldOptions o;
  o.intersection_probability(0.0).midblock_crossing_probability(0.0).curve_probability(0.0);
  for (uint64_t seed = 0; seed < 4; ++seed) {
    const auto net = generate_road_network(o, seed, 300.0);
    CHECK(net.roads.size() == 1);
    CHECK(net.crossings.empty());
    CHECK(net.surfaces.size() == 1);
    // No curves: the centre line is straight (end-to-end distance = length).
    const auto& c = net.roads[0].center;
    CHECK((c.back() - c.front()).norm() == Approx(net.roads[0].length()).epsilon(1e-9));
  }
}

TEST_CASE("dashed dividers are one continuous map line", "[data][synthetic]") {
  SyntheticWorldOptions o;
  o.min_lanes(3).max_lanes(3).dashed_probability(1.0).intersection_probability(0.0).midblock_crossing_probability(0.0);
  o.curve_probability(0.0);  // offset curves of arcs are longer or shorter than the centre line
  const auto net = generate_road_network(o, 5, 250.0);
  int dashed = 0;
  for (const auto& d : net.dividers) {
    if (d.kind == DividerKind::kLane) {
      CHECK(d.dashed);
      ++dashed;
      CHECK(flexmap::geometry::polyline_length(d.line) == Approx(net.roads[0].length()).margin(1e-6));
    }
  }
  CHECK(dashed == 4);  // 3 lanes per direction: 2 lane dividers each side
}
