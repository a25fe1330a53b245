#pragma once
// The part the datasets read from a copy on disk share (nuScenes, Argoverse 2; docs/datasets.md).
// Each indexes its split into key frames in scene order, with per frame and configured camera the
// camera's native intrinsics, its extrinsics, its ego pose and its image file; and keeps the patch
// elements around each frame in a GT cache (gt_cache.h). A sample is then built one way, here:
// the frame's header from the index; per requested camera the image fitted to data.image_size by
// the dataset's ImageFit (image_loader.h), the intrinsics through the same fit, and steps 2-4 of
// the GT pipeline on the cached patch (dataset_index.h view_gt).
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/data/dataset.h"
#include "flexmap/data/gt_cache.h"
#include "flexmap/data/image_loader.h"
#include "flexmap/geometry/camera.h"

namespace flexmap::data {

class CachedGtDataset : public Dataset {
 public:
  const SceneLayout& scenes() const override { return layout_; }
  std::vector<std::string> camera_names() const override { return cameras_; }
  // Throws flexmap::Error (kInput) for an index outside [0, size()).
  std::string token(int64_t index) const override;
  const GtCache& gt_cache() const { return cache_; }

 protected:
  // One camera of one frame, as the index has it.
  struct CameraSource {
    geometry::Intrinsics intrinsics;  // native, at the image file's size
    geometry::Rigid3 cam_to_ego;      // camera (OpenCV) -> the frame's ego (Sample::ego_to_global)
    geometry::Rigid3 ego_to_global;   // the ego pose at the camera's own timestamp
    std::string image_path;
  };

  // `name` names the dataset in errors ("nuScenes", "Argoverse 2").
  CachedGtDataset(DataOptions options, Split split, std::string name)
      : Dataset(std::move(options), split), name_(std::move(name)) {}
  // Called once by the dataset's constructor, after indexing: the configured cameras in rig order,
  // the frames' scenes and the split's GT cache.
  void set_contents(std::vector<std::string> cameras, SceneLayout layout, GtCache cache);

  // Frame `index` (in range): token, scene, scene_name, timestamp and ego_to_global set.
  virtual Sample frame(int64_t index) const = 0;
  // Camera `camera` (into camera_names()) of frame `index`.
  virtual CameraSource camera(int64_t index, size_t camera) const = 0;
  // How an image of these native intrinsics reaches data.image_size.
  virtual ImageFit fit(const geometry::Intrinsics& native) const = 0;
  // data.<dataset>.reduced_decode.
  virtual bool reduced_decode() const = 0;

 private:
  Sample load(int64_t index, const SampleRequest& request) const final;

  std::string name_;
  std::vector<std::string> cameras_;
  SceneLayout layout_;
  GtCache cache_;
};

}  // namespace flexmap::data
