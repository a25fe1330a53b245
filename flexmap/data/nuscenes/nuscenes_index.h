#pragma once
// The samples of one split, resolved through the tables (docs/datasets.md, "Frames"):
//   - scenes in the split list's order, each followed from first_sample_token along `next`;
//   - per sample its LIDAR_TOP key frame: the ego pose at the LiDAR's timestamp and the LiDAR's
//     calibration give the sample's reference frame, where MapTR centres and turns its map patch
//     (geometry/patch_frame.h: lidar2global's x, y and yaw); it is the GT's ego frame and the view
//     frames' origin;
//   - per configured camera channel its key frame: the image file, its size, the intrinsics and
//     camera -> reference, composed through the ego pose at the camera's own timestamp
//     (ref_to_global^-1 * ego_to_global(t_cam) * cam_to_ego), as the devkit does.
// Every problem is collected, not just the first: a split-list scene the tables lack, a broken
// prev / next chain, a sample without one of the channels or without LIDAR_TOP, a key frame whose
// ego pose or calibrated sensor is unknown, a scene whose log is unknown. A scene with a problem
// is left out of the index.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexmap/data/dataset_index.h"
#include "flexmap/data/nuscenes/tables.h"
#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::nuscenes {

using data::Problem;

struct CameraFrame {
  std::string channel;
  std::string filename;  // relative to the root
  int64_t timestamp = 0;
  int64_t width = 0, height = 0;
  Eigen::Matrix3d intrinsic = Eigen::Matrix3d::Identity();  // at width x height
  geometry::Rigid3 cam_to_reference;                        // camera (OpenCV) -> the sample's reference frame
  geometry::Rigid3 ego_to_global;                           // ego pose at the camera's timestamp
};

struct IndexedSample {
  std::string token;
  int64_t timestamp = 0;  // us (the sample's, = its LIDAR_TOP key frame's)
  int64_t scene = 0;      // index into SplitIndex::scene_names
  geometry::Rigid3 reference_to_global;
  std::string lidar_filename;
  std::vector<CameraFrame> cameras;  // in SplitIndex::channels order
};

struct SplitIndex {
  std::vector<std::string> channels;
  std::vector<IndexedSample> samples;  // scene after scene, in chain order
  std::vector<std::string> scene_names;
  std::vector<std::string> scene_locations;  // per scene (the log's location = the map file's name)
  std::vector<int64_t> scene_lengths;
  std::vector<Problem> problems;
};

// `scene_names` in split order; `channels` the camera channels every sample must have.
SplitIndex index_split(const NuscenesTables& tables, const std::vector<std::string>& scene_names,
                       const std::vector<std::string>& channels);

// The scene names of `split` in a split file (a JSON object: split name -> list of names).
// Throws flexmap::Error naming the file for a missing file, malformed JSON or an unknown split.
inline std::vector<std::string> read_split_list(const std::string& split_file, const std::string& split) {
  return data::read_split_list(split_file, split, "data.nuscenes.split_file");
}

}  // namespace flexmap::data::nuscenes
