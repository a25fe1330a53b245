#pragma once
// Pieces every dataset reader's index uses: the problems an index collects (all of them, for
// flexmap_prepare's preflight), the official split lists, the cameras the configurations use.
#include <string>
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::data {

struct Problem {
  std::string where;  // file, scene / log or sample
  std::string what;
  std::string str() const { return where + ": " + what; }
};

// Prints every problem to stderr ("problem: <where>: <what>"), then throws flexmap::Error (input)
// naming `root` and their count: a preflight's end when it found any.
[[noreturn]] void fail_with_problems(const std::vector<Problem>& problems, const std::string& root);

// The names of `split` in a split file (a JSON object: split name -> list of names). Throws
// flexmap::Error naming the file (and `option`, the config key that chose it) for a missing file,
// malformed JSON or an unknown split.
std::vector<std::string> read_split_list(const std::string& split_file, const std::string& split,
                                         const std::string& option);

// The cameras the configurations of data.camera_configs use, in `rig_order` (others after them).
std::vector<std::string> configured_cameras(const DataOptions& options, const std::vector<std::string>& rig_order);

// Throws flexmap::Error (kInput) "<label>: N problem(s) in <what> (flexmap_prepare lists them
// all):" with the first five, when there are any.
void throw_if_problems(const std::vector<Problem>& problems, const std::string& label, const std::string& what);

// Steps 2-4 of the GT pipeline for one camera of a sample: the cached patch elements (ego frame)
// to the camera's view frame, resampled to num_points. Errors get "<token>: <camera>" in front.
std::vector<geometry::ViewElement> view_gt(const std::vector<geometry::MapElement>& patch,
                                           const geometry::CameraModel& camera, const geometry::GtOptions& gt,
                                           int64_t num_points, const std::string& token);

}  // namespace flexmap::data
