#include <cmath>

#include "flexmap/data/synthetic/trajectory.h"
#include "support/catch.h"

using flexmap::Rng;
using namespace flexmap::data;
using namespace flexmap::data::synthetic;

TEST_CASE("the ego stays in its lane and heads along the road", "[data][synthetic]") {
  SyntheticOptions o;
  const auto net = generate_road_network(o.world(), 9, required_road_length(o));
  const Road& road = net.roads[0];
  for (uint64_t seed = 0; seed < 10; ++seed) {
    Rng rng(seed);
    const auto t = draw_trajectory(road, o, rng);
    CHECK(t.speed >= o.speed()[0]);
    CHECK(t.speed <= o.speed()[1]);
    CHECK(t.lane_offset < 0);  // right-hand traffic: a lane right of the centre line
    CHECK(t.lane_offset > -road.right_width());
    for (int f = 0; f < o.frames_per_scene(); ++f) {
      const double time = f * o.frame_interval();
      const auto pose = ego_pose(road, t, time);
      const double s = t.s_start + t.speed * time;
      CHECK(s <= road.length());
      // Lateral position: within the lane (wobble <= lane_width / 2 - 1.2 m).
      const Eigen::Vector2d tangent = road.tangent(s);
      const Eigen::Vector2d normal(-tangent.y(), tangent.x());
      const double lateral = (pose.translation.head<2>() - road.point(s)).dot(normal);
      CHECK(std::abs(lateral - t.lane_offset) <= 0.5 * road.lane_width - 1.2 + 1e-6);
      // Heading within 5 deg of the road direction; planar pose.
      const double yaw_road = std::atan2(tangent.y(), tangent.x());
      CHECK(std::abs(flexmap::geometry::wrap_angle(pose.yaw() - yaw_road)) < 5.0 * 3.14159265358979 / 180.0);
      CHECK(pose.translation.z() == 0);
      CHECK(std::abs(pose.rotation(2, 2) - 1.0) < 1e-12);
    }
  }
}
