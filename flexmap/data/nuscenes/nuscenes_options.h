#pragma once
// Options of the nuScenes reader (YAML node `data.nuscenes`, docs/datasets.md).
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::data {

struct NuscenesOptions {
  TORCH_ARG(std::string, root) = "data/nuscenes";     // holds <version>/, maps/expansion/, samples/
  TORCH_ARG(std::string, version) = "v1.0-trainval";  // the table folder (v1.0-trainval, v1.0-mini, ...)
  // Scene names per split (a JSON object: split name -> scene names); the official lists by default.
  TORCH_ARG(std::string, split_file) = "configs/splits/nuscenes.json";
  TORCH_ARG(std::string, train_split) = "train";  // v1.0-mini: mini_train
  TORCH_ARG(std::string, val_split) = "val";      // v1.0-mini: mini_val
  // Folder of the GT caches (gt_<split>.bin) and the val split's ground_truth.json; "" = <root>/flexmap_cache.
  TORCH_ARG(std::string, cache_dir) = "";
  // Decode JPEGs at 1/2, 1/4 or 1/8 size (libjpeg's DCT scaling) when that still covers data.image_size.
  TORCH_ARG(bool, reduced_decode) = true;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, root, version, split_file, train_split, val_split, cache_dir, reduced_decode)
    v.check(!version().empty(), "version", "must name the table folder, e.g. v1.0-trainval");
    v.check(!train_split().empty() && !val_split().empty(), "train_split", "split names must not be empty");
  }
  // The cache folder: cache_dir, or <root>/flexmap_cache.
  std::string cache_folder() const { return cache_dir().empty() ? root() + "/flexmap_cache" : cache_dir(); }
};

}  // namespace flexmap::data
