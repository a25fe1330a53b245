#pragma once
// Camera images of the synthetic world: every pixel's ray (through the pixel centre) is intersected
// with the ground plane z = 0; ground hits closer than the render distance take the ground
// texture's colour (mip level from the pixel footprint) faded into the horizon fog, the rest is a
// sky gradient. Then per-image photometric jitter (brightness, contrast, colour temperature) and
// Gaussian-like pixel noise. Output: cv::Mat CV_8UC3 in **RGB** order, height x width of the
// camera's intrinsics. Deterministic: all randomness comes from `PhotometricDraw` and `noise_seed`.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/ground_texture.h"
#include "flexmap/data/synthetic/synthetic_options.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::synthetic {

// The scene's colours, drawn from its RNG (asphalt tone, paint wear, sky, fog, ...).
SceneLook draw_scene_look(const SyntheticOptions& options, Rng& rng);

// Per-image photometric parameters.
struct PhotometricDraw {
  float gain[3] = {1, 1, 1};  // per channel (brightness x colour temperature)
  float contrast = 1;
  float noise_sigma = 0;  // in 0..255 units
};
PhotometricDraw draw_photometric(const SyntheticPhotometricOptions& options, Rng& rng);

struct RenderSettings {
  double render_distance = 70.0;  // m; farther ground is fog
};

// Renders one camera. `ego_to_global` must be planar (the ego stands on the ground: z = 0, only yaw).
cv::Mat render_camera(const GroundTexture& ground, const SceneLook& look, const geometry::CameraModel& camera,
                      const geometry::Rigid3& ego_to_global, const PhotometricDraw& photometric, uint64_t noise_seed,
                      const RenderSettings& settings);

// The box (global, m) of the ground the cameras see within `render_distance`: ground hits of a
// 17 x 17 grid of rays per camera (far hits pulled in to render_distance), the camera centres, and
// `margin`. What the texture of a sample must cover.
void visible_ground_box(const std::vector<geometry::CameraModel>& cameras, const geometry::Rigid3& ego_to_global,
                        double render_distance, double margin, Eigen::Vector2d& lo, Eigen::Vector2d& hi);

// The ground point (global x, y) seen through pixel (u, v) (pixel-edge coordinates, so the centre
// of pixel (i, j) is (i + 0.5, j + 0.5)), or false when the ray does not hit the ground.
bool pixel_ground_point(const geometry::CameraModel& camera, const geometry::Rigid3& ego_to_global, double u, double v,
                        Eigen::Vector2d& ground);

}  // namespace flexmap::data::synthetic
