#pragma once
// What a dataset contributes to the registry (flexmap/data/registry/dataset_registry.h): its
// `data.dataset` name, its factory, and what flexmap_prepare needs of it. Each dataset library
// defines one `dataset_entry()` returning this.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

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

}  // namespace flexmap::data
