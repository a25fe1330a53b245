#pragma once
// The dataset named by data.dataset, for one split.
#include <memory>

#include "flexmap/data/dataset.h"

namespace flexmap::data {

// The registry's entry named by data.dataset makes it (dataset_registry.h). Throws flexmap::Error
// (config, key data.dataset) for a name the registry does not know.
std::shared_ptr<const Dataset> make_dataset(const DataOptions& options, Split split);

}  // namespace flexmap::data
