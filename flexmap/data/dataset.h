#pragma once
// The dataset interface (docs/design.md 1.6) that the synthetic world, nuScenes and Argoverse 2
// implement, and the only view of data that the loader, the batch sampler, prediction, model
// evaluation, the trainer, the benchmarks and the apps have.
//
// A sample is one timestamp of one scene: per camera its image (at data.image_size), its
// calibration and its view-frame ground truth. Calibration (intrinsics, sensor -> ego) and poses
// serve the GT pipeline, the pv_seg targets, the scene-level mIoU and the drawings only; they are
// never model input. Samples are numbered scene after scene (scenes()): the temporal context of
// a sample is its predecessors in the same scene.
//
// Implementations are immutable after construction and `sample` is thread-safe: the loader calls
// it from several worker threads at once, for any index in any order.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/scene_layout.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data {

enum class Split { kTrain = 0, kVal = 1 };
const char* split_name(Split split);  // "train" / "val"

struct CameraView {
  std::string name;  // camera stream, e.g. CAM_FRONT
  // Intrinsics at data.image_size and camera -> the sample's ego frame (Sample::ego_to_global),
  // composed through this camera's own ego pose where the dataset has one (not model input).
  geometry::CameraModel camera;
  geometry::Rigid3 ego_to_global;         // ego pose at this camera's own timestamp (information)
  cv::Mat image;                          // CV_8UC3 RGB [H, W] = data.image_size; empty without images
  std::vector<geometry::ViewElement> gt;  // view frame, m, resampled to the request's points
};

struct Sample {
  std::string token;               // unique sample id (nuScenes sample token, AV2 "<log>/<ts>", ...)
  int64_t index = 0;               // dataset index
  int64_t scene = 0;               // scene number in scenes()
  int64_t frame = 0;               // position in the scene (0 = first)
  std::string scene_name;          // scene identity as the dataset names it (nuScenes name, AV2 log id)
  int64_t timestamp = 0;           // us
  geometry::Rigid3 ego_to_global;  // the view frames' reference pose (the GT's ego)
  std::vector<CameraView> views;   // the requested cameras, in request order
};

struct SampleRequest {
  std::vector<std::string> cameras;  // streams to load; empty = every camera, in camera_names() order
  int64_t num_points = 0;            // points per GT element; 0 = data.gt.num_points
  bool with_images = true;           // false: calibration and GT only
};

class Dataset {
 public:
  explicit Dataset(DataOptions options, Split split) : options_(std::move(options)), split_(split) {}
  virtual ~Dataset() = default;
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;

  // The scene layout: size, scenes, positions, T-frame sequences.
  virtual const SceneLayout& scenes() const = 0;
  // Every camera stream the dataset has, in rig order.
  virtual std::vector<std::string> camera_names() const = 0;
  // The token of sample `index` (Sample::token) without loading it.
  virtual std::string token(int64_t index) const = 0;
  // Sample `index`. Throws flexmap::Error naming the sample (token or index) for an index out of
  // range, an unknown camera, or data that cannot be read.
  Sample sample(int64_t index, const SampleRequest& request = {}) const;

  int64_t size() const { return scenes().size(); }
  const DataOptions& options() const { return options_; }
  Split split() const { return split_; }
  const std::vector<int64_t>& image_size() const { return options_.image_size(); }  // [H, W]
  // The indices of the sequence of up to `num_frames` frames ending at `index` (SceneLayout).
  std::vector<int64_t> sequence(int64_t index, int64_t num_frames) const {
    return scenes().sequence(index, num_frames);
  }

 protected:
  // sample() after its range check.
  virtual Sample load(int64_t index, const SampleRequest& request) const = 0;

 private:
  DataOptions options_;
  Split split_;
};

}  // namespace flexmap::data
