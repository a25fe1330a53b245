#pragma once
// flexmap_prepare's preflight of a nuScenes copy (docs/datasets.md): every problem found, not just
// the first — tables that do not load, tables that do not reference each other (nuscenes_index.h),
// split-list scenes the tables lack, missing map locations, map versions before 1.3, missing
// image files of the configured channels.
#include <memory>
#include <string>
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/data/dataset.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"

namespace flexmap::data::nuscenes {

struct PreflightReport {
  std::vector<Problem> problems;
  std::vector<std::string> splits;       // the split names checked
  std::vector<int64_t> samples, scenes;  // per split, the samples and scenes indexed without problems
  int64_t images_checked = 0;
  int64_t maps_checked = 0;
  double table_seconds = 0;
  std::shared_ptr<const NuscenesTables> tables;  // kept, so that the datasets built next reuse them
};

// Checks both splits of `options` (data.nuscenes.train_split and val_split).
PreflightReport preflight(const DataOptions& options);

}  // namespace flexmap::data::nuscenes
