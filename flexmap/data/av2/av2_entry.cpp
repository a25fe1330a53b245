#include "flexmap/data/av2/av2_entry.h"

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/av2/av2_preflight.h"
#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/dataset_index.h"

namespace flexmap::data::av2 {

namespace {

// Preflight (every problem listed), then the GT caches of both splits; the val split.
std::shared_ptr<const Dataset> prepare(const DataOptions& options) {
  const auto& a = options.av2();
  spdlog::info("flexmap_prepare: checking {}", a.root());
  const auto report = preflight(options);
  for (size_t s = 0; s < report.splits.size(); ++s) {
    spdlog::info(
        "split {}: {} logs ({} excluded), {} samples of {} sweeps taken ({} dropped: a ring camera without "
        "an image within {} ms)",
        report.splits[s], report.logs[s], report.excluded[s], report.samples[s], report.candidates[s],
        report.dropped[s], a.camera_tolerance_ms());
  }
  spdlog::info("logs indexed in {:.1f} s; {} map archives checked", report.seconds, report.maps_checked);
  if (!report.problems.empty()) fail_with_problems(report.problems, a.root());
  return build_split_caches<Av2Dataset>(options);
}

std::string image_path(const Dataset& dataset, int64_t i, size_t v) {
  const auto* d = dynamic_cast<const Av2Dataset*>(&dataset);
  if (d == nullptr) throw runtime_error("av2", "image_path: the dataset is not an Argoverse 2 dataset");
  const auto& index = d->index();
  const auto& s = index.samples[static_cast<size_t>(i)];
  return camera_image_path(index.log_dirs[static_cast<size_t>(s.log)], index.cameras[v], s.cameras[v].timestamp_ns);
}

}  // namespace

DatasetEntry dataset_entry() {
  DatasetEntry e;
  e.name = "av2";
  e.make = make_av2_dataset;
  e.prepare = prepare;
  e.image_path = image_path;
  e.cache_folder = [](const DataOptions& o) { return o.av2().cache_folder(); };
  e.val_split = [](const DataOptions& o) { return o.av2().val_split(); };
  return e;
}

}  // namespace flexmap::data::av2
