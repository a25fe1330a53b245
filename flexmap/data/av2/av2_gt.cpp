#include "flexmap/data/av2/av2_gt.h"

#include <filesystem>
#include <memory>
#include <system_error>

#include "flexmap/data/av2/av2_map_gt.h"
#include "flexmap/data/av2/map_archive.h"
#include "flexmap/data/gt_cache_build.h"

namespace flexmap::data::av2 {
namespace {

// Bumped whenever the extraction (av2_map_gt.cpp, map_elements.cpp) changes its output.
constexpr uint64_t kExtractionVersion = 1;

}  // namespace

GtCacheStamp av2_gt_cache_stamp(const Av2SplitIndex& index, const std::string& split, const geometry::GtOptions& gt) {
  GtCacheStamp stamp;
  stamp.settings_hash = StampHasher().add("av2").value(kExtractionVersion).value(gt.patch_size()).digest();
  StampHasher h;
  h.add(split);
  for (const auto& s : index.samples) {
    h.add(s.token).value(s.log);
    h.add(s.reference_to_city.rotation.data(), 9 * sizeof(double));
    h.add(s.reference_to_city.translation.data(), 3 * sizeof(double));
  }
  for (const auto& file : index.map_files) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    const auto time = std::filesystem::last_write_time(file, ec);
    h.add(file).value(ec ? uint64_t{0} : static_cast<uint64_t>(size));
    h.value(ec ? int64_t{0} : static_cast<int64_t>(time.time_since_epoch().count()));
  }
  stamp.dataset_hash = h.digest();
  return stamp;
}

GtCache build_av2_gt_cache(const Av2SplitIndex& index, const geometry::GtOptions& gt, int threads, bool show_progress,
                           const std::string& label) {
  std::vector<std::vector<int64_t>> groups(index.log_ids.size());
  for (size_t i = 0; i < index.samples.size(); ++i) {
    groups[static_cast<size_t>(index.samples[i].log)].push_back(static_cast<int64_t>(i));
  }
  auto open = [&](size_t g) -> SampleElements {
    auto map = std::make_shared<const Av2Map>(Av2Map::load(index.map_files[g]));
    return [map, &index, &gt](int64_t i) {
      const Av2Sample& s = index.samples[static_cast<size_t>(i)];
      return av2_patch_elements(*map, s.reference_to_city, gt.patch_size(), "sample " + s.token);
    };
  };
  return build_gt_cache(static_cast<int64_t>(index.samples.size()), groups, open, threads, show_progress, label);
}

GtCache load_or_build_av2_gt_cache(const std::string& path, const Av2SplitIndex& index, const std::string& split,
                                   const geometry::GtOptions& gt, int threads, bool show_progress) {
  return load_or_build_gt_cache(path, av2_gt_cache_stamp(index, split, gt), static_cast<int64_t>(index.samples.size()),
                                [&] { return build_av2_gt_cache(index, gt, threads, show_progress, "GT " + split); });
}

}  // namespace flexmap::data::av2
