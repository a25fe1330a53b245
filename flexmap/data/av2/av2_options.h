#pragma once
// Options of the Argoverse 2 reader (YAML node `data.av2`, docs/datasets.md).
#include <cstdint>
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::data {

struct Av2Options {
  TORCH_ARG(std::string, root) = "data/av2/sensor";  // holds train/, val/, test/ with one folder per log
  // Log ids per split (a JSON object: split name -> log ids); the official lists by default.
  TORCH_ARG(std::string, split_file) = "configs/splits/av2.json";
  // Logs left out of every split (a JSON object of lists; MapTRv2's six failed logs); "" = none.
  TORCH_ARG(std::string, excluded_logs_file) = "configs/splits/av2_excluded_logs.json";
  TORCH_ARG(std::string, train_split) = "train";
  TORCH_ARG(std::string, val_split) = "val";
  // Folder of the GT caches (gt_<split>.bin) and the val split's ground_truth.json; "" = <root>/flexmap_cache.
  TORCH_ARG(std::string, cache_dir) = "";
  // Every k-th lidar sweep of a log is a sample (MapTRv2: every sweep for training, every 4th for validation).
  TORCH_ARG(int64_t, train_interval) = 1;
  TORCH_ARG(int64_t, val_interval) = 4;
  // A camera's nearest image must lie within this of the sweep (half a 20 Hz frame, inclusive, as
  // MapTRv2 / av2-api); otherwise the frame is dropped and counted.
  TORCH_ARG(double, camera_tolerance_ms) = 25.0;
  // The ego pose at a camera or sweep timestamp: the exact pose, else interpolated between the
  // poses around it when the nearer one is within this; otherwise an error naming the timestamp.
  TORCH_ARG(double, pose_tolerance_ms) = 10.0;
  // How images of another aspect ratio reach data.image_size: "crop" scales uniformly to cover
  // it and cuts the overflow (horizontal FOV kept for landscape targets; the portrait
  // ring_front_center loses rows), "stretch" scales x and y independently.
  TORCH_ARG(std::string, image_policy) = "crop";
  // Where a vertical crop is taken: 0 = top rows kept, 0.5 = centred, 1 = bottom rows kept.
  TORCH_ARG(double, crop_anchor_y) = 0.5;
  // Decode JPEGs at 1/2, 1/4 or 1/8 size (libjpeg's DCT scaling) when that still covers the target.
  TORCH_ARG(bool, reduced_decode) = true;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, root, split_file, excluded_logs_file, train_split, val_split, cache_dir, train_interval,
                   val_interval, camera_tolerance_ms, pose_tolerance_ms, image_policy, crop_anchor_y, reduced_decode)
    v.check(!train_split().empty() && !val_split().empty(), "train_split", "split names must not be empty");
    v.check(train_interval() >= 1, "train_interval", "must be >= 1");
    v.check(val_interval() >= 1, "val_interval", "must be >= 1");
    v.check(camera_tolerance_ms() >= 0, "camera_tolerance_ms", "must be >= 0");
    v.check(pose_tolerance_ms() >= 0, "pose_tolerance_ms", "must be >= 0");
    check_choice(v, "image_policy", image_policy(), {"crop", "stretch"});
    v.check(crop_anchor_y() >= 0 && crop_anchor_y() <= 1, "crop_anchor_y", "must be in [0, 1]");
  }
  // The cache folder: cache_dir, or <root>/flexmap_cache.
  std::string cache_folder() const { return cache_dir().empty() ? root() + "/flexmap_cache" : cache_dir(); }
};

}  // namespace flexmap::data
