#include "flexmap/data/registry/dataset_factory.h"

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/data/registry/dataset_registry.h"

namespace flexmap::data {

std::shared_ptr<const Dataset> make_dataset(const DataOptions& options, Split split) {
  const DatasetEntry* entry = find_dataset(options.dataset());
  if (entry == nullptr) {
    throw config_error("", "data.dataset",
                       "no reader for '" + options.dataset() + "' (registered: " + join(dataset_names()) + ")");
  }
  return entry->make(options, split);
}

}  // namespace flexmap::data
