#pragma once
// What a dataset contributes to the registry (flexmap/data/registry/dataset_registry.h): its
// `data.dataset` name, its factory, and what flexmap_prepare needs of it. Each dataset library
// defines one `dataset_entry()` returning this.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "flexmap/data/dataset.h"

namespace flexmap::data {

struct DatasetEntry {
  std::string name;  // the data.dataset value
  // The dataset of one split.
  std::function<std::shared_ptr<const Dataset>(const DataOptions&, Split)> make;
  // flexmap_prepare: checks the copy (every problem listed, then a flexmap::Error), builds the GT
  // caches of both splits and returns the val split. Empty: the dataset needs no preparation.
  std::function<std::shared_ptr<const Dataset>(const DataOptions&)> prepare;
  // The image file of view v of sample i of a dataset `prepare` returned (ground_truth.json).
  std::function<std::string(const Dataset&, int64_t i, size_t v)> image_path;
  // Where the GT caches and the val split's ground truth go, and the val split's name.
  std::function<std::string(const DataOptions&)> cache_folder;
  std::function<std::string(const DataOptions&)> val_split;
};

// The end of a `prepare`: both splits of dataset class D built (each builds or loads its GT cache,
// logged), the val split returned. D is a reader with a gt_cache() (nuScenes, AV2).
template <class D> std::shared_ptr<const D> build_split_caches(const DataOptions& options) {
  std::shared_ptr<const D> val;
  for (const Split split : {Split::kTrain, Split::kVal}) {
    auto d = std::make_shared<const D>(options, split);
    spdlog::info("GT cache {}: {} samples, {} elements", split_name(split), d->size(), d->gt_cache().num_elements());
    if (split == Split::kVal) val = d;
  }
  return val;
}

}  // namespace flexmap::data
