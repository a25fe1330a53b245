#include "flexmap/data/registry/dataset_factory.h"

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/synthetic/synthetic_factory.h"

namespace flexmap::data {

std::shared_ptr<const Dataset> make_dataset(const DataOptions& options, Split split) {
  if (options.dataset() == "synthetic") return synthetic::make_synthetic_dataset(options, split);
  if (options.dataset() == "nuscenes") return nuscenes::make_nuscenes_dataset(options, split);
  if (options.dataset() == "av2") return av2::make_av2_dataset(options, split);
  throw config_error("", "data.dataset",
                     "no reader for '" + options.dataset() + "' (synthetic, nuscenes and av2 have one)");
}

}  // namespace flexmap::data
