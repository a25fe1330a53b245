#pragma once
// The GT of an AV2 log at one pose in its ring cameras, as a Sample with grey stand-in images: for
// pictures and checks of logs that come without images (the fixture log).
#include <string>
#include <vector>

#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/dataset.h"
#include "flexmap/geometry/gt_options.h"
#include "flexmap/geometry/map_elements.h"

namespace flexmap::data::av2 {

// One view per ring camera (rig order), intrinsics scaled by `image_scale`, GT at
// gt.eval_num_points() from the patch elements (ego frame) of the pose.
Sample ring_gt_sample(const std::vector<geometry::MapElement>& patch, const Calibration& calibration,
                      const geometry::GtOptions& gt, double image_scale, const std::string& token);

}  // namespace flexmap::data::av2
