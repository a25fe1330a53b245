#pragma once
// The synthetic dataset generated on the fly (the embedded default: no files needed).
//
// Sample index -> (scene, frame) = (index / frames_per_scene, index % frames_per_scene), so
// consecutive indices of a scene are consecutive frames of one drive (temporal context, T > 1).
// A scene (road network, trajectory, rig jitter, colours) is a pure function of (seed, split,
// scene); a frame's images of (seed, split, scene, frame, camera). Nothing is cached or shared
// between calls, so `sample` is thread-safe and any index can be drawn in any order.
// Tokens: "synth-<seed>-<index>" for train, "synth-<seed>-val-<index>" for val.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/synthetic/ground_texture.h"
#include "flexmap/data/synthetic/renderer.h"
#include "flexmap/data/synthetic/road_network.h"
#include "flexmap/data/synthetic/trajectory.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::data::synthetic {

enum class Split { kTrain = 0, kVal = 1 };
const char* split_name(Split split);  // "train" / "val"

struct SyntheticView {
  std::string name;                              // camera stream, e.g. CAM_FRONT
  geometry::CameraModel camera;
  cv::Mat image;                                 // CV_8UC3, RGB, [H, W]
  std::vector<geometry::ViewElement> gt;         // view frame, m
};

struct SyntheticSample {
  std::string token;
  int64_t index = 0, scene = 0, frame = 0;
  int64_t timestamp = 0;                         // us
  geometry::Rigid3 ego_to_global;
  std::vector<SyntheticView> views;
};

// Everything of one scene that does not depend on the frame.
struct SyntheticScene {
  int64_t scene = 0;
  uint64_t seed = 0;                             // the scene's mixed seed
  RoadNetwork network;
  geometry::MapLayers layers;
  Trajectory trajectory;
  std::vector<geometry::CameraModel> rig;
  SceneLook look;
  PhotometricDraw photometric;                   // scene-level exposure / white balance
};

class SyntheticDataset {
 public:
  // `options` supplies data.synthetic, data.image_size and data.gt.
  SyntheticDataset(DataOptions options, Split split);

  int64_t size() const;
  int64_t num_scenes() const;
  int64_t frames_per_scene() const { return options_.synthetic().frames_per_scene(); }
  Split split() const { return split_; }
  const DataOptions& options() const { return options_; }
  // Stream names of the rig, in rig order.
  std::vector<std::string> camera_names() const;
  // Ground texture resolution used for this image size (m / texel).
  double texel_size() const;

  SyntheticScene scene(int64_t scene) const;
  std::string token(int64_t index) const;
  int64_t timestamp(int64_t scene, int64_t frame) const;
  geometry::Rigid3 ego_pose(const SyntheticScene& scene, int64_t frame) const;

  // One sample: the listed cameras (empty = the whole rig, in rig order), each with its image and
  // its view-frame GT resampled to `num_points` points (0 = data.gt.num_points). Throws
  // flexmap::Error for an index out of range or an unknown camera name.
  SyntheticSample sample(int64_t index, const std::vector<std::string>& cameras = {}, int64_t num_points = 0,
                         bool with_images = true) const;
  // The same for a scene already built (the nuScenes writer renders many frames of one scene).
  SyntheticSample sample(const SyntheticScene& scene, int64_t frame, const std::vector<std::string>& cameras = {},
                         int64_t num_points = 0, bool with_images = true) const;

 private:
  DataOptions options_;
  Split split_;
};

}  // namespace flexmap::data::synthetic
