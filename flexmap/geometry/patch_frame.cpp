#include "flexmap/geometry/patch_frame.h"

#include <cmath>

namespace flexmap::geometry {

Rigid3 lidar_patch_frame(const Rigid3& ego_to_global, const Rigid3& lidar_to_ego) {
  const Rigid3 lidar_to_global = ego_to_global * lidar_to_ego;
  const double yaw = lidar_to_global.yaw() + 0.5 * M_PI;
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw));
  // The vehicle's x axis turned by e about its z is cos(e) * x + sin(e) * y; seen from above it
  // points along u when its cross product with u vanishes and its dot product is positive.
  const Eigen::Vector2d x = ego_to_global.rotation.col(0).head<2>(), y = ego_to_global.rotation.col(1).head<2>();
  auto cross = [&u](const Eigen::Vector2d& a) { return a.x() * u.y() - a.y() * u.x(); };
  double e = std::atan2(-cross(x), cross(y));
  if ((std::cos(e) * x + std::sin(e) * y).dot(u) < 0) e += M_PI;
  Rigid3 out;
  out.rotation = ego_to_global.rotation * Rigid3::from_yaw(e).rotation;
  const Eigen::Vector3d ground =
      ego_to_global.apply(Eigen::Vector3d(lidar_to_ego.translation.x(), lidar_to_ego.translation.y(), 0.0));
  out.translation = Eigen::Vector3d(lidar_to_global.translation.x(), lidar_to_global.translation.y(), ground.z());
  return out;
}

}  // namespace flexmap::geometry
