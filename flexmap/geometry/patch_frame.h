#pragma once
// The reference frame of a nuScenes sample, placed where MapTR places its map patch
// (VectorizedLocalMap.gen_vectorized_samples with lidar2global = ego2global * lidar2ego):
//   - origin x, y: the LiDAR's global x, y through the full lidar2global (its height and the ego
//     pose's roll and pitch move it: about 3 cm per degree of tilt for a LiDAR 1.84 m up);
//   - yaw: the LiDAR's (MapTR's quaternion_yaw, the rotated +x axis) plus 90 degrees. nuScenes'
//     LIDAR_TOP has x to the right and y forward, this project's ego frame x forward and y left, so
//     a MapTR vector (x, y) in its LiDAR axes is (y, -x) here, exactly;
//   - the rest of the frame: the vehicle's rotation (roll and pitch kept, so the ground plane is
//     the car's and the cameras' calibrations stay relative to it) turned about its own z until its
//     yaw is the one above, and the origin's height that of the ground point under the LiDAR on the
//     car's ground plane.
#include "flexmap/geometry/transform.h"

namespace flexmap::geometry {

// The frame above from the ego (vehicle) pose at the LiDAR's timestamp and the LiDAR's calibration.
Rigid3 lidar_patch_frame(const Rigid3& ego_to_global, const Rigid3& lidar_to_ego);

}  // namespace flexmap::geometry
