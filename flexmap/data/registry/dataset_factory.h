#pragma once
// The dataset named by data.dataset, for one split.
#include <memory>

#include "flexmap/data/dataset.h"

namespace flexmap::data {

// Throws flexmap::Error (config, key data.dataset) for a dataset that has no reader yet.
std::shared_ptr<const Dataset> make_dataset(const DataOptions& options, Split split);

}  // namespace flexmap::data
