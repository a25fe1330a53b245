#include "flexmap/data/nuscenes/nuscenes_gt.h"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <system_error>
#include <thread>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/data/nuscenes/map_expansion.h"

namespace flexmap::data::nuscenes {
namespace {

// Bumped whenever the extraction (map_expansion.cpp, map_elements.cpp) changes its output.
constexpr uint64_t kExtractionVersion = 2;  // 2: invalid polygons and empty holes left out

// The global-frame box around a sample that holds its patch at any rotation, with the margin
// the boundary cut uses (map_elements.h).
Box patch_box(const geometry::Rigid3& reference_to_global, double patch_size) {
  const double r = patch_size * 0.5 * std::sqrt(2.0) + geometry::kBoundaryCutMargin + 1.0;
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
  ProgressOptions po;
  po.unit = "samples";
  Progress progress(label, static_cast<int64_t>(index.samples.size()), po);
  if (!show_progress) progress.set_sink([](const std::string&, bool) {});
  std::vector<std::vector<geometry::MapElement>> elements(index.samples.size());
  // Scenes of one location run together, so each map file is read once.
  std::map<std::string, std::vector<int64_t>> scenes_of_location;
  for (size_t s = 0; s < index.scene_locations.size(); ++s) {
    scenes_of_location[index.scene_locations[s]].push_back(static_cast<int64_t>(s));
  }
  std::vector<int64_t> scene_start(index.scene_lengths.size() + 1, 0);
  for (size_t s = 0; s < index.scene_lengths.size(); ++s) scene_start[s + 1] = scene_start[s] + index.scene_lengths[s];
  std::atomic<int64_t> done{0};
  for (const auto& [location, scenes] : scenes_of_location) {
    const LocationMap map = LocationMap::load(map_expansion_path(root, location), threads);
    std::vector<int64_t> samples;
    for (const int64_t s : scenes) {
      for (int64_t i = scene_start[static_cast<size_t>(s)]; i < scene_start[static_cast<size_t>(s) + 1]; ++i) {
        samples.push_back(i);
      }
    }
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    // Every thread takes samples until none is left; the calling thread also draws the progress.
    auto work = [&](bool draw) {
      for (size_t k; (k = next.fetch_add(1)) < samples.size();) {
        const auto& s = index.samples[static_cast<size_t>(samples[k])];
        try {
          const auto layers = map.query(patch_box(s.reference_to_global, gt.patch_size()));
          elements[static_cast<size_t>(samples[k])] =
              geometry::build_patch_elements(layers, s.reference_to_global, gt.patch_size(), "sample " + s.token);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
          next = samples.size();
        }
        ++done;
        if (draw) progress.set_done(done.load());
      }
    };
    std::vector<std::thread> pool;
    try {
      for (int t = 1; t < threads; ++t) pool.emplace_back(work, false);
    } catch (const std::system_error&) {
      // Fewer threads than asked for: the ones started and this one do the work.
    }
    work(true);
    for (auto& t : pool) t.join();
    progress.set_done(done.load());
    if (error) std::rethrow_exception(error);
  }
  progress.finish();
  GtCache cache;
  for (const auto& e : elements) cache.add(e);
  return cache;
}

GtCache load_or_build_gt_cache(const std::string& path, const SplitIndex& index, const std::string& root,
                               const std::string& version, const std::string& split, const geometry::GtOptions& gt,
                               int threads, bool show_progress) {
  const GtCacheStamp stamp = gt_cache_stamp(index, root, version, split, gt);
  std::string why;
  if (auto cache = GtCache::read(path, stamp, why)) {
    if (cache->size() == static_cast<int64_t>(index.samples.size())) return std::move(*cache);
    why = "holds " + std::to_string(cache->size()) + " samples, the split has " + std::to_string(index.samples.size());
  }
  spdlog::info("{}: {}; building it ({} samples)", path, why, index.samples.size());
  GtCache cache = build_gt_cache(index, root, gt, threads, show_progress, "GT " + split);
  cache.write(path, stamp);
  return cache;
}

}  // namespace flexmap::data::nuscenes
