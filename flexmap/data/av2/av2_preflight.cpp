#include "flexmap/data/av2/av2_preflight.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/av2/map_archive.h"

namespace flexmap::data::av2 {

Av2PreflightReport preflight(const DataOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  Av2PreflightReport report;
  for (const Split split : {Split::kTrain, Split::kVal}) {
    report.splits.push_back(split_label(options, split));
    Av2SplitIndex index;
    try {
      index = index_split(options, split, threads);
    } catch (const Error& e) {  // the split list or the excluded list
      report.problems.push_back({"split " + report.splits.back(), e.what()});
    }
    for (const auto& p : index.problems) report.problems.push_back(p);
    for (const auto& file : index.map_files) {
      try {
        (void)Av2Map::load(file);
      } catch (const Error& e) {
        report.problems.push_back({"map", e.what()});
      }
      ++report.maps_checked;
    }
    report.logs.push_back(static_cast<int64_t>(index.log_ids.size()));
    report.samples.push_back(static_cast<int64_t>(index.samples.size()));
    report.candidates.push_back(index.candidate_frames);
    report.dropped.push_back(index.dropped_frames);
    report.excluded.push_back(static_cast<int64_t>(index.excluded_logs.size()));
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace flexmap::data::av2
