#pragma once
// Building a split's GT cache (gt_cache.h), shared by the dataset readers: samples come in
// groups that share one map (a nuScenes location, an AV2 log); each group's map is opened once,
// then its samples run on `threads` threads with a progress bar (the calling thread draws it).
// The first error stops the build and is rethrown.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flexmap/data/gt_cache.h"
#include "flexmap/geometry/map_elements.h"

namespace flexmap::data {

// The patch elements of one sample (dataset index) of an opened group.
using SampleElements = std::function<std::vector<geometry::MapElement>(int64_t sample)>;
// Opens group g (reads its map) and returns the function for its samples.
using OpenGroup = std::function<SampleElements(size_t group)>;

// A cache of `num_samples` samples; `groups` partition [0, num_samples).
GtCache build_gt_cache(int64_t num_samples, const std::vector<std::vector<int64_t>>& groups, const OpenGroup& open,
                       int threads, bool show_progress, const std::string& label);

// The cache at `path` when its stamp matches and it holds `num_samples` samples; otherwise (with
// a log line saying why) `build()`, written atomically.
GtCache load_or_build_gt_cache(const std::string& path, const GtCacheStamp& stamp, int64_t num_samples,
                               const std::function<GtCache()>& build);

}  // namespace flexmap::data
