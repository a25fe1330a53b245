#pragma once
// The synthetic dataset generated on the fly (the embedded default: no files needed), one
// implementation of data::Dataset.
//
// Sample index -> (scene, frame) = (index / frames_per_scene, index % frames_per_scene), so
// consecutive indices of a scene are consecutive frames of one drive (temporal context, T > 1);
// the last scene is shorter when frames_per_scene does not divide the split's size.
// A scene (road network, trajectory, rig jitter, colours) is a pure function of (seed, split,
// scene); a frame's images of (seed, split, scene, frame, camera). Nothing is cached or shared
// between calls, so `sample` is thread-safe and any index can be drawn in any order.
// Tokens: "synth-<seed>-<index>" for train, "synth-<seed>-val-<index>" for val.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/dataset.h"
#include "flexmap/data/synthetic/ground_texture.h"
#include "flexmap/data/synthetic/renderer.h"
#include "flexmap/data/synthetic/road_network.h"
#include "flexmap/data/synthetic/trajectory.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::data::synthetic {

using data::Split;
using data::split_name;

// Everything of one scene that does not depend on the frame.
struct SyntheticScene {
  int64_t scene = 0;
  uint64_t seed = 0;  // the scene's mixed seed
  RoadNetwork network;
  geometry::MapLayers layers;
  Trajectory trajectory;
  std::vector<geometry::CameraModel> rig;  // camera -> ego at the sample's timestamp
  std::vector<double> fire_offsets;        // per rig camera: when it fires after the sample's timestamp, s
  SceneLook look;
  PhotometricDraw photometric;  // scene-level exposure / white balance
};

// Ground texture resolution for data.image_size (m / texel): data.synthetic.texel_size, or about one
// texel per pixel at 6 m from a 70 deg camera, within [0.04, 0.12] m.
double ground_texel_size(const DataOptions& options);

class SyntheticDataset : public Dataset {
 public:
  // `options` supplies data.synthetic, data.image_size and data.gt.
  SyntheticDataset(DataOptions options, Split split);

  const SceneLayout& scenes() const override { return layout_; }
  int64_t num_scenes() const { return layout_.num_scenes(); }
  int64_t frames_per_scene() const { return options().synthetic().frames_per_scene(); }
  // Stream names of the rig, in rig order.
  std::vector<std::string> camera_names() const override;
  // Ground texture resolution used for this image size (m / texel).
  double texel_size() const { return ground_texel_size(options()); }

  SyntheticScene scene(int64_t scene) const;
  std::string token(int64_t index) const override;
  int64_t timestamp(int64_t scene, int64_t frame) const;
  geometry::Rigid3 ego_pose(const SyntheticScene& scene, int64_t frame) const;

  using Dataset::sample;
  // Dataset::sample for a scene already built (the nuScenes writer renders many frames of one
  // scene). Throws flexmap::Error for an unknown camera name.
  Sample sample(const SyntheticScene& scene, int64_t frame, const SampleRequest& request = {}) const;

 protected:
  Sample load(int64_t index, const SampleRequest& request) const override;

 private:
  SceneLayout layout_;
};

}  // namespace flexmap::data::synthetic
