#pragma once
// Options of the synthetic driving world (YAML node `data.synthetic`, docs/synthetic_world.md).
// Header-only like every option struct; every field is validated in `visit`.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::data {

// One camera of a custom rig (rig: custom). Angles in degrees, position in the ego frame (m).
struct SyntheticCameraOptions {
  TORCH_ARG(std::string, name) = "";
  TORCH_ARG(double, yaw_deg) = 0.0;    // optical axis about ego +z: 0 forward, 90 left
  TORCH_ARG(double, pitch_deg) = 0.0;  // positive tilts the optical axis down
  TORCH_ARG(double, roll_deg) = 0.0;
  TORCH_ARG(double, hfov_deg) = 70.0;                          // horizontal field of view
  TORCH_ARG(std::vector<double>, position) = {1.5, 0.0, 1.5};  // [x, y, z] in the ego frame, m
  // When the camera fires relative to the sample's timestamp (its LiDAR key frame), ms: the image
  // is taken from the ego pose of that moment, as a real rig's cameras fire in turn.
  TORCH_ARG(double, fire_offset_ms) = 0.0;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, name, yaw_deg, pitch_deg, roll_deg, hfov_deg, position, fire_offset_ms)
    v.check(fire_offset_ms() >= -100 && fire_offset_ms() <= 100, "fire_offset_ms", "must be in [-100, 100] ms");
    v.check(!name().empty(), "name", "must not be empty");
    v.check(pitch_deg() > -60 && pitch_deg() < 60, "pitch_deg", "must be in (-60, 60)");
    v.check(roll_deg() > -45 && roll_deg() < 45, "roll_deg", "must be in (-45, 45)");
    v.check(hfov_deg() >= 10 && hfov_deg() <= 160, "hfov_deg", "must be in [10, 160]");
    v.check(position().size() == 3, "position", "must be [x, y, z]");
    v.check(position().size() == 3 && position()[2] > 0.2 && position()[2] < 10, "position",
            "camera height z must be in (0.2, 10) m");
  }
};

// Road network generation (road_network.h).
struct SyntheticWorldOptions {
  TORCH_ARG(int64_t, min_lanes) = 1;  // lanes per direction, inclusive range
  TORCH_ARG(int64_t, max_lanes) = 4;
  TORCH_ARG(std::vector<double>, lane_width) = {3.0, 3.8};       // [min, max] m
  TORCH_ARG(double, curve_probability) = 0.4;                    // a road piece is an arc (else straight)
  TORCH_ARG(std::vector<double>, curve_radius) = {40.0, 250.0};  // [min, max] m
  TORCH_ARG(double, intersection_probability) = 0.5;             // per straight piece long enough for one
  TORCH_ARG(double, t_junction_probability) = 0.3;               // an intersection has one side road only
  TORCH_ARG(double, crossing_probability) = 0.7;                 // per intersection arm
  TORCH_ARG(double, midblock_crossing_probability) = 0.2;        // per straight piece without intersection
  TORCH_ARG(double, dashed_probability) = 0.8;                   // lane dividers dashed (else solid)
  TORCH_ARG(double, sidewalk_width) = 3.0;                       // m, beyond the kerb

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, min_lanes, max_lanes, lane_width, curve_probability, curve_radius, intersection_probability,
                   t_junction_probability, crossing_probability, midblock_crossing_probability, dashed_probability,
                   sidewalk_width)
    v.check(min_lanes() >= 1 && min_lanes() <= 4, "min_lanes", "must be in [1, 4]");
    v.check(max_lanes() >= min_lanes() && max_lanes() <= 4, "max_lanes", "must be in [min_lanes, 4]");
    v.check(lane_width().size() == 2 && lane_width()[0] >= 2.0 && lane_width()[1] >= lane_width()[0] &&
                lane_width()[1] <= 5.0,
            "lane_width", "must be [min, max] with 2 <= min <= max <= 5");
    v.check(curve_radius().size() == 2 && curve_radius()[0] >= 25.0 && curve_radius()[1] >= curve_radius()[0],
            "curve_radius", "must be [min, max] with 25 <= min <= max (m)");
    for (auto [p, key] : {std::pair{curve_probability(), "curve_probability"},
                          {intersection_probability(), "intersection_probability"},
                          {t_junction_probability(), "t_junction_probability"},
                          {crossing_probability(), "crossing_probability"},
                          {midblock_crossing_probability(), "midblock_crossing_probability"},
                          {dashed_probability(), "dashed_probability"}}) {
      v.check(p >= 0.0 && p <= 1.0, key, "must be a probability in [0, 1]");
    }
    v.check(sidewalk_width() >= 0.0 && sidewalk_width() <= 20.0, "sidewalk_width", "must be in [0, 20] m");
  }
};

// Photometric variation and noise (renderer.h). Magnitudes are the half-widths of uniform draws.
struct SyntheticPhotometricOptions {
  TORCH_ARG(double, brightness) = 0.25;         // multiplicative gain 1 +- brightness (per scene and camera)
  TORCH_ARG(double, contrast) = 0.2;            // contrast 1 +- contrast
  TORCH_ARG(double, color_temperature) = 0.08;  // red/blue gain shift +- this
  TORCH_ARG(double, noise_std) = 0.03;          // max Gaussian pixel noise sigma (fraction of full scale)
  TORCH_ARG(double, paint_wear) = 0.35;         // max fraction of paint contrast lost to wear

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, brightness, contrast, color_temperature, noise_std, paint_wear)
    v.check(brightness() >= 0 && brightness() < 0.9, "brightness", "must be in [0, 0.9)");
    v.check(contrast() >= 0 && contrast() < 0.9, "contrast", "must be in [0, 0.9)");
    v.check(color_temperature() >= 0 && color_temperature() < 0.5, "color_temperature", "must be in [0, 0.5)");
    v.check(noise_std() >= 0 && noise_std() <= 0.3, "noise_std", "must be in [0, 0.3]");
    v.check(paint_wear() >= 0 && paint_wear() < 0.9, "paint_wear", "must be in [0, 0.9)");
  }
};

struct SyntheticOptions {
  TORCH_ARG(int64_t, seed) = 0;  // the world is a pure function of (seed, split, index)
  TORCH_ARG(int64_t, num_train_samples) = 8000;
  TORCH_ARG(int64_t, num_val_samples) = 400;
  TORCH_ARG(int64_t, frames_per_scene) = 40;            // consecutive indices of a scene are consecutive frames
  TORCH_ARG(double, frame_interval) = 0.5;              // s between frames (nuScenes key frames: 2 Hz)
  TORCH_ARG(std::vector<double>, speed) = {3.0, 12.0};  // [min, max] ego speed, m/s
  TORCH_ARG(std::string, rig) = "nuscenes6";            // nuscenes6 | av2_7 | custom
  TORCH_ARG(std::vector<SyntheticCameraOptions>, cameras) = {};  // rig: custom
  TORCH_ARG(double, height_jitter) = 0.05;                       // per-scene camera height change, +- m
  TORCH_ARG(double, pitch_jitter_deg) = 1.0;                     // per-scene camera pitch change, +- deg
  TORCH_ARG(double, render_distance) = 70.0;                     // ground farther than this (m) is fog
  TORCH_ARG(double, texel_size) = 0.0;  // ground texture resolution, m; 0 = from the image width
  // Principal point row as a fraction of the image height (0.5 = the centre). Below 0.5 the image
  // is the lower part of a taller one: a top crop that drops sky, as BEV pipelines crop the top rows.
  TORCH_ARG(double, principal_row) = 0.5;
  TORCH_ARG(SyntheticWorldOptions, world) = {};
  TORCH_ARG(SyntheticPhotometricOptions, photometric) = {};

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, seed, num_train_samples, num_val_samples, frames_per_scene, frame_interval, speed, rig, cameras,
                   height_jitter, pitch_jitter_deg, render_distance, texel_size, principal_row, world, photometric)
    v.check(seed() >= 0, "seed", "must be >= 0");
    v.check(num_train_samples() >= 0, "num_train_samples", "must be >= 0");
    v.check(num_val_samples() >= 0, "num_val_samples", "must be >= 0");
    v.check(frames_per_scene() >= 1 && frames_per_scene() <= 1000, "frames_per_scene", "must be in [1, 1000]");
    v.check(frame_interval() > 0 && frame_interval() <= 5, "frame_interval", "must be in (0, 5] s");
    v.check(speed().size() == 2 && speed()[0] >= 0 && speed()[1] >= speed()[0] && speed()[1] <= 40, "speed",
            "must be [min, max] with 0 <= min <= max <= 40 m/s");
    check_choice(v, "rig", rig(), {"nuscenes6", "av2_7", "custom"});
    v.check(rig() != "custom" || !cameras().empty(), "cameras", "rig: custom needs at least one camera");
    v.check(rig() == "custom" || cameras().empty(), "cameras", "only used with rig: custom");
    v.check(height_jitter() >= 0 && height_jitter() < 0.5, "height_jitter", "must be in [0, 0.5) m");
    v.check(pitch_jitter_deg() >= 0 && pitch_jitter_deg() < 10, "pitch_jitter_deg", "must be in [0, 10) deg");
    v.check(render_distance() >= 10 && render_distance() <= 200, "render_distance", "must be in [10, 200] m");
    v.check(texel_size() == 0 || (texel_size() >= 0.01 && texel_size() <= 0.5), "texel_size",
            "must be 0 (automatic) or in [0.01, 0.5] m");
    v.check(principal_row() >= 0.0 && principal_row() <= 1.0, "principal_row", "must be in [0, 1]");
  }
};

}  // namespace flexmap::data
