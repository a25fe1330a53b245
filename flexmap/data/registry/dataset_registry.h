#pragma once
// The datasets by name: one entry per dataset library (synthetic, nuscenes, av2). The names that
// `data.dataset` accepts, data::make_dataset and flexmap_prepare all read this list.
#include <string>
#include <vector>

#include "flexmap/data/dataset_entry.h"

namespace flexmap::data {

// Every registered dataset, in a fixed order.
const std::vector<DatasetEntry>& dataset_registry();

// The entry named `name`, or null.
const DatasetEntry* find_dataset(const std::string& name);

// The registered names ("synthetic", "nuscenes", "av2").
std::vector<std::string> dataset_names();

}  // namespace flexmap::data
