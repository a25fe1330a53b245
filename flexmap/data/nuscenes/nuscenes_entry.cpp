#include "flexmap/data/nuscenes/nuscenes_entry.h"

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/data/dataset_index.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/preflight.h"

namespace flexmap::data::nuscenes {

namespace {

// Preflight (every problem listed), then the GT caches of both splits; the val split.
std::shared_ptr<const Dataset> prepare(const DataOptions& options) {
  const auto& n = options.nuscenes();
  spdlog::info("flexmap_prepare: checking {} / {}", n.root(), n.version());
  const auto report = preflight(options);
  for (size_t s = 0; s < report.splits.size(); ++s) {
    spdlog::info("split {}: {} scenes, {} samples without problems", report.splits[s], report.scenes[s],
                 report.samples[s]);
  }
  spdlog::info("tables read in {:.1f} s; {} image files and {} map files checked", report.table_seconds,
               report.images_checked, report.maps_checked);
  if (!report.problems.empty()) fail_with_problems(report.problems, n.root());
  return build_split_caches<NuscenesDataset>(options);
}

std::string image_path(const Dataset& dataset, int64_t i, size_t v) {
  const auto* d = dynamic_cast<const NuscenesDataset*>(&dataset);
  if (d == nullptr) throw runtime_error("nuscenes", "image_path: the dataset is not a nuScenes dataset");
  return d->root() + "/" + d->index().samples[static_cast<size_t>(i)].cameras[v].filename;
}

}  // namespace

DatasetEntry dataset_entry() {
  DatasetEntry e;
  e.name = "nuscenes";
  e.make = make_nuscenes_dataset;
  e.prepare = prepare;
  e.image_path = image_path;
  e.cache_folder = [](const DataOptions& o) { return o.nuscenes().cache_folder(); };
  e.val_split = [](const DataOptions& o) { return o.nuscenes().val_split(); };
  return e;
}

}  // namespace flexmap::data::nuscenes
