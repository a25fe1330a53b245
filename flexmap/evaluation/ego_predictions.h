#pragma once
// External BEV predictions in the ego frame (meta.frame "ego", one frame per sample, docs/design.md 4.1)
// moved into each camera's view frame with the ground-truth pipeline: FOV clip, rotation, crop to
// bev_range, pieces shorter than min_piece_length dropped (geometry::ego_elements_to_view), the
// paper's baseline protocol. Each piece keeps its source element's class and score; a prediction
// cut into several pieces gives several detections. Crossings (class "ped_crossing") given as
// closed rings (first point == last, >= 4 points) are clipped as areas, everything else as lines.
// The camera of each view comes from the ground-truth frame's "camera" metadata.
#include <set>
#include <string>

#include "flexmap/evaluation/result_file.h"
#include "flexmap/geometry/gt_options.h"

namespace flexmap::evaluation {

// A view-frame prediction file with one frame per ground-truth frame whose stream is in `views`.
// Throws an input error naming the frame when a GT frame lacks "camera", when a GT sample has no
// ego-frame prediction frame, or when an ego-frame sample has no GT frame at all.
ResultFile ego_predictions_to_views(const ResultFile& ego_predictions, const ResultFile& ground_truth,
                                    const std::set<std::string>& views, const geometry::GtOptions& gt_options,
                                    int64_t num_threads);

}  // namespace flexmap::evaluation
