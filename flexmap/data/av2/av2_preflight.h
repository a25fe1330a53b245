#pragma once
// flexmap_prepare's preflight of an AV2 copy (docs/datasets.md): every problem found, not just the
// first — split-list logs missing from the root, log folders that cannot be read (calibration,
// poses, image and lidar folders: av2_index.h), sweeps without a pose, map archives that do not parse.
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/data/dataset_index.h"

namespace flexmap::data::av2 {

struct Av2PreflightReport {
  std::vector<Problem> problems;
  std::vector<std::string> splits;                          // the split names checked
  std::vector<int64_t> logs, samples, candidates, dropped;  // per split
  std::vector<int64_t> excluded;                            // per split, logs left out by the excluded list
  int64_t maps_checked = 0;
  double seconds = 0;
};

// Checks both splits of `options` (data.av2.train_split and val_split).
Av2PreflightReport preflight(const DataOptions& options);

}  // namespace flexmap::data::av2
