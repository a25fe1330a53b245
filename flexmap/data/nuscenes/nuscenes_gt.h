#pragma once
// The GT cache of a nuScenes split (gt_cache.h): per sample the patch elements around its
// reference frame (MapTR's patch frame at LIDAR_TOP), from the map expansion of its scene's
// location. Built on `threads` threads with a progress bar, written atomically, and reused while
// its stamp matches.
#include <memory>
#include <string>

#include "flexmap/data/gt_cache.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"
#include "flexmap/geometry/gt_options.h"

namespace flexmap::data::nuscenes {

// The stamp of a split's cache: the settings hash covers patch_size and the extraction version,
// the dataset hash the version, split name, sample tokens, reference poses, scene locations and
// the sizes of their map files.
GtCacheStamp gt_cache_stamp(const SplitIndex& index, const std::string& root, const std::string& version,
                            const std::string& split, const geometry::GtOptions& gt);

// The patch elements of every sample of `index`. Throws flexmap::Error naming the map file or
// the sample for a bad map or bad geometry.
GtCache build_gt_cache(const SplitIndex& index, const std::string& root, const geometry::GtOptions& gt, int threads,
                       bool show_progress, const std::string& label);

// The cache at `path`: read when its stamp matches; otherwise (with a log line saying why) built
// and written atomically.
GtCache load_or_build_gt_cache(const std::string& path, const SplitIndex& index, const std::string& root,
                               const std::string& version, const std::string& split, const geometry::GtOptions& gt,
                               int threads, bool show_progress = true);

}  // namespace flexmap::data::nuscenes
