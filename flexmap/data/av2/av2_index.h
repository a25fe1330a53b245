#pragma once
// The samples of one AV2 split (docs/datasets.md, "Argoverse 2"):
//   - logs in split-list order, the excluded logs left out (counted);
//   - per log every interval-th lidar sweep is a candidate frame; each configured ring camera
//     takes its image nearest to the sweep, which must lie within data.av2.camera_tolerance_ms
//     (inclusive), else the frame is dropped and counted;
//   - the frame's reference is the ego pose at the sweep (city_SE3_egovehicle): the GT's ego and
//     the view frames' origin (MapTRv2's patch origin);
//   - per camera: the ego pose at its own image's timestamp and camera -> reference =
//     reference^-1 * ego(t_cam) * camera -> ego.
// Every problem is collected: a log missing from the root, a log folder that cannot be read
// (calibration, poses, map, image folders), a sweep without a pose. A log with a problem is left out.
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/data/av2/av2_options.h"
#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/dataset_index.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::av2 {

struct Av2CameraFrame {
  int64_t timestamp_ns = 0;           // the image's
  geometry::Intrinsics intrinsics;    // at the native image size
  geometry::Rigid3 cam_to_reference;  // camera (OpenCV) -> the sample's reference (ego at the sweep)
  geometry::Rigid3 ego_to_city;       // ego pose at the image's timestamp
};

struct Av2Sample {
  std::string token;         // "<log id>/<sweep timestamp ns>"
  int64_t timestamp_ns = 0;  // the sweep's
  int64_t log = 0;           // index into Av2SplitIndex::log_ids
  geometry::Rigid3 reference_to_city;
  std::vector<Av2CameraFrame> cameras;  // in Av2SplitIndex::cameras order
};

struct Av2SplitIndex {
  std::vector<std::string> cameras;
  std::vector<Av2Sample> samples;  // log after log, in time order
  std::vector<std::string> log_ids, log_dirs, map_files, cities;
  std::vector<int64_t> log_lengths;
  std::vector<Problem> problems;
  std::vector<std::string> excluded_logs;  // split logs left out by data.av2.excluded_logs_file
  int64_t candidate_frames = 0;            // sweeps considered
  int64_t dropped_frames = 0;              // ... without an image of every camera within the tolerance
};

// The log ids of a split, and the excluded ids (data.av2.split_file, excluded_logs_file).
std::vector<std::string> split_logs(const Av2Options& options, const std::string& split);
std::vector<std::string> excluded_logs(const Av2Options& options);

// The index of `log_ids` (split `split`: its folder is looked in first) for `cameras`, taking
// every `interval`-th sweep. Logs are read on `threads` threads.
Av2SplitIndex index_av2_split(const Av2Options& options, const std::string& split,
                              const std::vector<std::string>& log_ids, const std::vector<std::string>& cameras,
                              int64_t interval, int threads);

}  // namespace flexmap::data::av2
