#pragma once
// Scene-level mIoU over scene maps (the paper's second mIoU): the per-view predictions of every
// evaluated sample of a scene (score >= eval.score_threshold) are moved with the GT poses
// (view -> ego through the camera, ego -> global through "ego_pose") into one map of the scene,
// and so is the scene's ground truth (the union of the same views' GT). Both are drawn with the
// per-sample mIoU's line width and resolution (eval.line_width; metres per pixel of eval.canvas over
// eval.miou_range) on a canvas over the scene's extent (the union of its views' bev_range squares
// in the global frame), and IoU per class = sum over scenes of |pred & gt| / sum of |pred | gt|.
// Unlike the per-sample mIoU, a line seen in several samples counts once, at its place in the map.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "flexmap/evaluation/miou.h"

namespace flexmap::evaluation {

// One scene's canvas: the MiouSettings of a canvas in the global frame (range = its extent, m).
struct SceneCanvas {
  MiouSettings settings;
  size_t pixels() const { return static_cast<size_t>(settings.height) * static_cast<size_t>(settings.width); }
};

// The canvas of one scene from the GT views of its samples (every view needs "camera" and
// "ego_pose"), margin one line width. Throws an input error naming the scene when the canvas
// would exceed max_pixels (default 64 M px: 2.4 km x 2.4 km at 0.3 m/px); SceneMapMiou turns that
// into its note (the per-sample mIoU and AP go on).
SceneCanvas scene_canvas(const std::vector<std::vector<const ResultFrame*>>& samples,
                         const std::vector<double>& bev_range, const MiouSettings& s,
                         size_t max_pixels = size_t{64} << 20);

// Accumulates the scene-level mIoU of one camera configuration as its samples complete, in any
// order and from several threads: a scene's maps exist from its first completed sample to its
// last, so memory holds the scenes in progress, not all of them.
class SceneMapMiou {
 public:
  // samples: the configuration's samples (GT views each). The scene of a sample is its first
  // view's "scene". note() says why nothing is computed ("" when it is): a frame without "scene",
  // "camera" or "ego_pose".
  SceneMapMiou(const std::vector<std::vector<const ResultFrame*>>& samples, const std::vector<double>& bev_range,
               const MiouSettings& s);
  ~SceneMapMiou();
  SceneMapMiou(const SceneMapMiou&) = delete;
  SceneMapMiou& operator=(const SceneMapMiou&) = delete;

  const std::string& note() const { return note_; }
  size_t num_scenes() const;

  // Sample si has all its views; preds[i] is the prediction frame of its view i (nullptr: none).
  // Thread-safe. When it is its scene's last sample, the scene's pixel counts are added.
  void add_sample(size_t si, const std::vector<const ResultFrame*>& preds);

  // After every sample was added.
  MiouResult result() const;

 private:
  struct Scene;
  std::vector<std::vector<const ResultFrame*>> samples_;
  std::vector<double> bev_range_;
  MiouSettings settings_;
  std::string note_;
  std::vector<std::unique_ptr<Scene>> scenes_;
  std::vector<size_t> scene_of_;  // [sample] index into scenes_
};

}  // namespace flexmap::evaluation
