#include "flexmap/data/synthetic/trajectory.h"

#include <algorithm>
#include <cmath>

namespace flexmap::data::synthetic {

double required_road_length(const SyntheticOptions& o) {
  return 60.0 + o.speed()[1] * o.frame_interval() * static_cast<double>(o.frames_per_scene() - 1) + 90.0;
}

Trajectory draw_trajectory(const Road& main, const SyntheticOptions& o, Rng& rng) {
  Trajectory t;
  t.s_start = rng.uniform(55.0, 65.0);
  t.speed = rng.uniform(o.speed()[0], o.speed()[1]);
  const int lane = static_cast<int>(rng.integer(0, main.lanes_right - 1));
  t.lane_offset = -(lane + 0.5) * main.lane_width;
  t.wobble = rng.uniform(0.0, std::max(0.0, 0.5 * main.lane_width - 1.2));
  t.wavelength = rng.uniform(40.0, 150.0);
  t.phase = rng.uniform(0.0, 6.283185307179586);
  return t;
}

geometry::Rigid3 ego_pose(const Road& main, const Trajectory& t, double time) {
  const double s = std::min(t.s_start + t.speed * time, main.length());
  const double k = 6.283185307179586 / t.wavelength;
  const double offset = t.lane_offset + t.wobble * std::sin(k * s + t.phase);
  const double slope = t.wobble * k * std::cos(k * s + t.phase);  // d offset / d s
  const Eigen::Vector2d p = main.point(s, offset);
  const Eigen::Vector2d tangent = main.tangent(s);
  const double yaw = std::atan2(tangent.y(), tangent.x()) + std::atan(slope);
  return geometry::Rigid3::from_yaw(yaw, Eigen::Vector3d(p.x(), p.y(), 0.0));
}

}  // namespace flexmap::data::synthetic
