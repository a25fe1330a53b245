#pragma once
// The GT cache of an AV2 split (gt_cache.h): per sample the patch elements around the ego at its
// sweep (av2_map_gt.h), from its log's map archive. Built on `threads` threads with a progress
// bar, written atomically, reused while its stamp matches.
#include <string>

#include "flexmap/data/av2/av2_index.h"
#include "flexmap/data/gt_cache.h"
#include "flexmap/geometry/gt_options.h"

namespace flexmap::data::av2 {

// The settings hash covers patch_size and the extraction version; the dataset hash the split
// name, sample tokens, reference poses and the map files' sizes and times.
GtCacheStamp av2_gt_cache_stamp(const Av2SplitIndex& index, const std::string& split, const geometry::GtOptions& gt);

GtCache build_av2_gt_cache(const Av2SplitIndex& index, const geometry::GtOptions& gt, int threads, bool show_progress,
                           const std::string& label);

GtCache load_or_build_av2_gt_cache(const std::string& path, const Av2SplitIndex& index, const std::string& split,
                                   const geometry::GtOptions& gt, int threads, bool show_progress = true);

}  // namespace flexmap::data::av2
