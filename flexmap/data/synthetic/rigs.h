#pragma once
// Camera rigs of the synthetic world. Every camera is a level-ish pinhole with square pixels; the
// intrinsics follow the configured image size [H, W]: fx = fy = (W / 2) / tan(hfov / 2), principal
// point at column W / 2 and row principal_row * H (data.synthetic.principal_row, default the
// centre). All cameras of a rig share the image size (the model stacks them).
//   nuscenes6: CAM_FRONT, CAM_FRONT_LEFT, CAM_FRONT_RIGHT, CAM_BACK, CAM_BACK_LEFT, CAM_BACK_RIGHT at
//              the approximate nuScenes yaws 0, 55, -55, 180, 110, -110 deg, 70 deg HFOV (back 110),
//              about 1.5 m high, firing as on the real car (fire_offset_ms, before the LiDAR key frame):
//              -35, -43, -27.5, -10, -0.5, -20 ms;
//   av2_7:     ring_front_center (the portrait camera: a narrow 47 deg HFOV), ring_front_left/right
//              (+-45 deg), ring_side_left/right (+-99 deg), ring_rear_left/right (+-153 deg), 62 deg
//              HFOV, 1.4 m high, firing with the sweep;
//   custom:    the cameras listed under data.synthetic.cameras.
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/synthetic_options.h"
#include "flexmap/geometry/camera.h"

namespace flexmap::data::synthetic {

// The camera list of a named rig (before any per-scene jitter). Throws flexmap::Error (kConfig) for
// an unknown rig name.
std::vector<SyntheticCameraOptions> rig_cameras(const SyntheticOptions& options);

// One pinhole camera for an image of height x width px, principal point at row principal_row * height.
geometry::CameraModel make_camera(const SyntheticCameraOptions& camera, int64_t height, int64_t width,
                                  double principal_row = 0.5);

// The rig of one scene: the named rig with its height and pitch jittered by the scene's RNG
// (height_jitter, pitch_jitter_deg) and its principal point row.
std::vector<geometry::CameraModel> make_scene_rig(const SyntheticOptions& options, int64_t height, int64_t width,
                                                  Rng& rng);

}  // namespace flexmap::data::synthetic
