#include "flexmap/data/nuscenes/nuscenes_gt.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <system_error>

#include "flexmap/data/gt_cache_build.h"
#include "flexmap/data/nuscenes/map_expansion.h"

namespace flexmap::data::nuscenes {
namespace {

// Bumped whenever the extraction (map_expansion.cpp, map_elements.cpp) changes its output.
// 2: invalid polygons and empty holes left out; 3: MapTR's order of operations, crossing holes,
// zero-width artefacts removed.
constexpr uint64_t kExtractionVersion = 3;

// The global-frame box around a sample that holds its patch at any rotation (with 1 m to spare).
Box patch_box(const geometry::Rigid3& reference_to_global, double patch_size) {
  const double r = patch_size * 0.5 * std::sqrt(2.0) + 1.0;
  const Eigen::Vector2d c = reference_to_global.translation.head<2>();
  return {c - Eigen::Vector2d(r, r), c + Eigen::Vector2d(r, r)};
}

}  // namespace

GtCacheStamp gt_cache_stamp(const SplitIndex& index, const std::string& root, const std::string& version,
                            const std::string& split, const geometry::GtOptions& gt) {
  GtCacheStamp stamp;
  stamp.settings_hash = StampHasher().value(kExtractionVersion).value(gt.patch_size()).digest();
  StampHasher h;
  h.add(version).add(split);
  for (const auto& s : index.samples) {
    h.add(s.token).value(s.scene);
    h.add(s.reference_to_global.rotation.data(), 9 * sizeof(double));
    h.add(s.reference_to_global.translation.data(), 3 * sizeof(double));
  }
  // Each map file by size and modification time (an edited map makes the cache stale).
  std::map<std::string, std::pair<uint64_t, int64_t>> files;
  for (const auto& loc : index.scene_locations) {
    std::error_code ec;
    const std::string path = map_expansion_path(root, loc);
    const auto size = std::filesystem::file_size(path, ec);
    const auto time = std::filesystem::last_write_time(path, ec);
    files[loc] = {ec ? 0 : size, ec ? 0 : static_cast<int64_t>(time.time_since_epoch().count())};
  }
  for (const auto& [loc, f] : files) h.add(loc).value(f.first).value(f.second);
  stamp.dataset_hash = h.digest();
  return stamp;
}

GtCache build_gt_cache(const SplitIndex& index, const std::string& root, const geometry::GtOptions& gt, int threads,
                       bool show_progress, const std::string& label) {
  // Scenes of one location form a group, so each map file is read once.
  std::map<std::string, std::vector<int64_t>> samples_of_location;
  int64_t first = 0;
  for (size_t s = 0; s < index.scene_lengths.size(); ++s) {
    auto& samples = samples_of_location[index.scene_locations[s]];
    for (int64_t i = 0; i < index.scene_lengths[s]; ++i) samples.push_back(first + i);
    first += index.scene_lengths[s];
  }
  std::vector<std::string> locations;
  std::vector<std::vector<int64_t>> groups;
  for (auto& [location, samples] : samples_of_location) {
    locations.push_back(location);
    groups.push_back(std::move(samples));
  }
  auto open = [&](size_t g) -> SampleElements {
    auto map = std::make_shared<const LocationMap>(LocationMap::load(map_expansion_path(root, locations[g]), threads));
    return [map, &index, &gt](int64_t i) {
      const auto& s = index.samples[static_cast<size_t>(i)];
      const auto layers = map->query(patch_box(s.reference_to_global, gt.patch_size()));
      return geometry::build_patch_elements(layers, s.reference_to_global, gt.patch_size(), "sample " + s.token);
    };
  };
  return data::build_gt_cache(static_cast<int64_t>(index.samples.size()), groups, open, threads, show_progress, label);
}

GtCache load_or_build_gt_cache(const std::string& path, const SplitIndex& index, const std::string& root,
                               const std::string& version, const std::string& split, const geometry::GtOptions& gt,
                               int threads, bool show_progress) {
  return data::load_or_build_gt_cache(
      path, gt_cache_stamp(index, root, version, split, gt), static_cast<int64_t>(index.samples.size()),
      [&] { return build_gt_cache(index, root, gt, threads, show_progress, "GT " + split); });
}

}  // namespace flexmap::data::nuscenes
