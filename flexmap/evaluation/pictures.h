#pragma once
// The pictures of one evaluated camera configuration (docs/evaluation.md): per view of the first
// `count` samples a BEV drawing (GT vs predictions) and, when the GT frame has a camera, the image
// with the predictions projected; per scene an assembled map (needs "camera" and "ego_pose" on
// every GT frame). PNGs under <dir>/vis/<config>/.
#include <cstdint>
#include <string>
#include <unordered_set>

#include "flexmap/evaluation/drawing.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/evaluation/result_file.h"

namespace flexmap::evaluation {

// The keys of the frames whose predictions write_config_pictures draws (for evaluate_file's kept_frames).
std::unordered_set<std::string> picture_frames(const ResultFile& gt, const NamedConfig& config, int64_t count);

// gt_dir: the folder image paths of GT frames are relative to. `pred` needs the frames of picture_frames.
void write_config_pictures(const std::string& dir, const ResultFile& gt, const ResultFile& pred,
                           const NamedConfig& config, int64_t count, const DrawSettings& ds, const std::string& gt_dir);

}  // namespace flexmap::evaluation
