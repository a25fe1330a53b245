#include "flexmap/data/synthetic/rigs.h"

#include <cmath>

#include <Eigen/Geometry>

#include "flexmap/core/error.h"

namespace flexmap::data::synthetic {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

SyntheticCameraOptions cam(const std::string& name, double yaw, double hfov, double x, double y, double z,
                           double fire_offset_ms = 0.0) {
  SyntheticCameraOptions c;
  c.name(name).yaw_deg(yaw).hfov_deg(hfov).position({x, y, z}).fire_offset_ms(fire_offset_ms);
  return c;
}

}  // namespace

std::vector<SyntheticCameraOptions> rig_cameras(const SyntheticOptions& options) {
  if (options.rig() == "nuscenes6") {
    // Fire offsets as on the real car: the cameras fire in turn as the LiDAR sweeps past them,
    // front left first, within 45 ms before the LiDAR key frame.
    return {cam("CAM_FRONT", 0, 70, 1.70, 0.00, 1.51, -35.0),
            cam("CAM_FRONT_LEFT", 55, 70, 1.52, 0.49, 1.51, -43.0),
            cam("CAM_FRONT_RIGHT", -55, 70, 1.52, -0.49, 1.51, -27.5),
            cam("CAM_BACK", 180, 110, 0.03, 0.00, 1.56, -10.0),
            cam("CAM_BACK_LEFT", 110, 70, 1.04, 0.48, 1.56, -0.5),
            cam("CAM_BACK_RIGHT", -110, 70, 1.04, -0.48, 1.56, -20.0)};
  }
  if (options.rig() == "av2_7") {
    return {cam("ring_front_center", 0, 47, 1.63, 0.00, 1.40),    cam("ring_front_left", 45, 62, 1.55, 0.25, 1.40),
            cam("ring_front_right", -45, 62, 1.55, -0.25, 1.40),  cam("ring_rear_left", 153, 62, -1.00, 0.50, 1.40),
            cam("ring_rear_right", -153, 62, -1.00, -0.50, 1.40), cam("ring_side_left", 99, 62, 1.00, 0.80, 1.40),
            cam("ring_side_right", -99, 62, 1.00, -0.80, 1.40)};
  }
  if (options.rig() == "custom") {
    if (options.cameras().empty())
      throw config_error("config", "data.synthetic.cameras", "rig: custom lists no camera");
    return options.cameras();
  }
  throw config_error("config", "data.synthetic.rig", "unknown rig '" + options.rig() + "'");
}

geometry::CameraModel make_camera(const SyntheticCameraOptions& c, int64_t height, int64_t width,
                                  double principal_row) {
  if (height <= 0 || width <= 0) throw input_error(c.name(), "image size must be positive");
  if (!(principal_row >= 0.0 && principal_row <= 1.0)) {
    throw input_error(c.name(), "principal_row must be in [0, 1], got " + std::to_string(principal_row));
  }
  geometry::CameraModel model;
  model.name = c.name();
  auto& k = model.intrinsics;
  k.width = static_cast<double>(width);
  k.height = static_cast<double>(height);
  k.fx = k.fy = 0.5 * k.width / std::tan(0.5 * c.hfov_deg() * kDeg);
  k.cx = 0.5 * k.width;
  k.cy = principal_row * k.height;
  // OpenCV axes of a level front camera in the ego frame: x right -> -y, y down -> -z, z fwd -> +x.
  Eigen::Matrix3d opencv_to_front;
  opencv_to_front << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(c.yaw_deg() * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(c.pitch_deg() * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(c.roll_deg() * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            opencv_to_front;
  const auto& p = c.position();
  if (p.size() != 3) throw input_error(c.name(), "position must be [x, y, z]");
  model.cam_to_ego = geometry::Rigid3::from_matrix(r, Eigen::Vector3d(p[0], p[1], p[2]), c.name());
  model.validate();
  return model;
}

std::vector<geometry::CameraModel> make_scene_rig(const SyntheticOptions& options, int64_t height, int64_t width,
                                                  Rng& rng) {
  const double dz = rng.uniform(-options.height_jitter(), options.height_jitter());
  std::vector<geometry::CameraModel> rig;
  for (auto c : rig_cameras(options)) {
    auto pos = c.position();
    pos[2] += dz;
    c.position(pos);
    c.pitch_deg(c.pitch_deg() + rng.uniform(-options.pitch_jitter_deg(), options.pitch_jitter_deg()));
    rig.push_back(make_camera(c, height, width, options.principal_row()));
  }
  return rig;
}

}  // namespace flexmap::data::synthetic
