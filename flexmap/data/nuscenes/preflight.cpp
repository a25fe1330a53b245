#include "flexmap/data/nuscenes/preflight.h"

#include <filesystem>
#include <set>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/map_expansion.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"

namespace flexmap::data::nuscenes {

PreflightReport preflight(const DataOptions& options) {
  PreflightReport report;
  const auto& n = options.nuscenes();
  auto& tables = report.tables;
  try {
    tables = shared_tables(options);
    report.table_seconds = tables->stats.seconds;
  } catch (const Error& e) {
    report.problems.push_back({"tables", e.what()});
    return report;
  }
  std::set<std::string> locations;
  for (const Split split : {Split::kTrain, Split::kVal}) {
    const std::string name = split == Split::kTrain ? n.train_split() : n.val_split();
    report.splits.push_back(name);
    std::vector<std::string> scenes;
    try {
      scenes = split_scenes(options, split);
    } catch (const Error& e) {
      report.problems.push_back({"split " + name, e.what()});
      report.samples.push_back(0);
      report.scenes.push_back(0);
      continue;
    }
    SplitIndex index = index_split(*tables, scenes, configured_channels(options));
    for (auto& p : index.problems) report.problems.push_back(std::move(p));
    report.samples.push_back(static_cast<int64_t>(index.samples.size()));
    report.scenes.push_back(static_cast<int64_t>(index.scene_names.size()));
    for (const auto& loc : index.scene_locations) locations.insert(loc);
    for (const auto& s : index.samples) {
      for (const auto& c : s.cameras) {
        std::error_code ec;
        ++report.images_checked;
        if (!std::filesystem::is_regular_file(n.root() + "/" + c.filename, ec)) {
          report.problems.push_back({"sample " + s.token, "missing image file " + n.root() + "/" + c.filename});
        }
      }
    }
  }
  for (const auto& loc : locations) {
    const std::string path = map_expansion_path(n.root(), loc);
    ++report.maps_checked;
    try {
      const std::string version = read_map_version(path);
      if (!map_version_supported(version)) {
        report.problems.push_back({path, version.empty() ? "no \"version\": map expansion 1.3 or later is needed"
                                                         : "map expansion version " + version +
                                                               " is not supported: FlexMap needs 1.3 or later"});
      }
    } catch (const Error& e) {
      report.problems.push_back({"location " + loc, e.what()});
    }
  }
  return report;
}

}  // namespace flexmap::data::nuscenes
