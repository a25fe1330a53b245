#include <cmath>

#include "flexmap/geometry/map_elements.h"
#include "flexmap/geometry/patch_frame.h"
#include "support/catch.h"

using namespace flexmap::geometry;

namespace {

// nuScenes' LIDAR_TOP calibration (x right, y forward, 1.84 m up, slightly tilted).
const Rigid3 kLidar = Rigid3::from_quaternion(0.7077955119163518, -0.006492242056004365, 0.010646214713995808,
                                              -0.7063073142877817, {0.943713, 0.0, 1.84023});

Rigid3 tilted_ego(double roll, double pitch, double yaw, const Eigen::Vector3d& t) {
  Rigid3 e;
  e.rotation = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  e.translation = t;
  return e;
}

}  // namespace

TEST_CASE("the patch frame is MapTR's lidar2global centre and yaw on a tilted pose", "[geometry][patch_frame]") {
  const double deg = M_PI / 180;
  const Rigid3 ego = tilted_ego(2 * deg, -1.5 * deg, 0.7, {400, 1100, 12});
  const Rigid3 lidar_to_global = ego * kLidar;
  const Rigid3 ref = lidar_patch_frame(ego, kLidar);
  // Centre: the LiDAR's global x, y (MapTR's patch_box), not the ground point under it on the car.
  CHECK((ref.translation.head<2>() - lidar_to_global.translation.head<2>()).norm() < 1e-9);
  const Eigen::Vector3d under = ego.apply(Eigen::Vector3d(kLidar.translation.x(), kLidar.translation.y(), 0));
  CHECK(ref.translation.z() == Approx(under.z()).margin(1e-9));
  // The two centres differ by the LiDAR's height times the tilt: 1.84 m * sin(2.5 deg) = 8 cm.
  const double tilt = std::acos(ego.rotation(2, 2));
  CHECK((ref.translation.head<2>() - under.head<2>()).norm() ==
        Approx(kLidar.translation.z() * std::sin(tilt)).epsilon(1e-6));
  CHECK(std::sin(tilt) * kLidar.translation.z() > 0.075);
  // Yaw: the LiDAR's + 90 degrees; the frame is the car's, turned about its own z.
  CHECK(std::abs(wrap_angle(ref.yaw() - lidar_to_global.yaw() - M_PI / 2)) < 1e-12);
  CHECK((ref.rotation.col(2) - ego.rotation.col(2)).norm() < 1e-12);
  CHECK((ref.rotation.transpose() * ref.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  // A map point in MapTR's patch frame (x right, y forward) is (y, -x) in this project's.
  const double psi = lidar_to_global.yaw();
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(420, 1130), Eigen::Vector2d(371.5, 1090.25)}) {
    const Eigen::Vector2d maptr = rotation_2d(-psi) * (p - lidar_to_global.translation.head<2>());
    const Eigen::Vector2d ours = global_to_ego_2d(p, ref);
    CHECK((ours - Eigen::Vector2d(maptr.y(), -maptr.x())).norm() < 1e-9);
  }
}

TEST_CASE("on a level pose the patch frame is the car's turned by the LiDAR's yaw error", "[geometry][patch_frame]") {
  const Rigid3 ego = Rigid3::from_yaw(-2.0, {10, 20, 0});
  const Rigid3 ref = lidar_patch_frame(ego, kLidar);
  const double error = wrap_angle(ref.yaw() - ego.yaw());
  CHECK(error * 180 / M_PI == Approx(0.1165).margin(1e-4));  // the real calibration's 0.12 degrees
  CHECK((ref.rotation - Rigid3::from_yaw(-2.0 + error).rotation).norm() < 1e-12);
  CHECK((ref.translation - ego.apply(Eigen::Vector3d(kLidar.translation.x(), kLidar.translation.y(), 0))).norm() <
        1e-12);
}
