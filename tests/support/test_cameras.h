#pragma once
// Hand-built cameras for the geometry tests: a pinhole camera on the ego, looking along ego yaw
// `yaw` (rad, 0 = forward, pi/2 = left), optionally pitched down by `pitch_down` and rolled by `roll`.
#include <string>

#include <Eigen/Geometry>

#include "flexmap/geometry/camera.h"

namespace flexmap::testing {

// OpenCV camera axes in the ego frame for a level front camera: columns = cam x (right) -> ego -y,
// cam y (down) -> ego -z, cam z (forward) -> ego +x.
inline Eigen::Matrix3d opencv_to_ego_front() {
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return r;
}

inline geometry::CameraModel make_camera(const std::string& name, double yaw, const Eigen::Vector3d& centre,
                                         double fx = 400, double cx = 400, double width = 800, double pitch_down = 0,
                                         double roll = 0) {
  geometry::CameraModel cam;
  cam.name = name;
  cam.intrinsics.fx = fx;
  cam.intrinsics.fy = fx;
  cam.intrinsics.cx = cx;
  cam.intrinsics.cy = 300;
  cam.intrinsics.width = width;
  cam.intrinsics.height = 600;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_down, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix() *
      opencv_to_ego_front();
  cam.cam_to_ego = geometry::Rigid3::from_matrix(r, centre);
  return cam;
}

}  // namespace flexmap::testing
