#pragma once
// The nuScenes v1.0 tables a map-learning reader needs (<root>/<version>/*.json): scene, sample,
// sample_data, calibrated_sensor, sensor, ego_pose, log. Only what the samples use is kept:
// sample_data key frames of the cameras and of LIDAR_TOP (sweeps, radar and other lidars are read
// and dropped), and the ego poses those key frames reference. Tokens are unique per table
// (checked over every row, kept or not). References between tables are not checked here: the
// split index (nuscenes_index.h) resolves them and reports every dangling one.
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "flexmap/data/nuscenes/token.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::nuscenes {

using TokenIndex = std::unordered_map<Token, int64_t, TokenHash>;
// The row index of `token`, -1 when absent.
inline int64_t lookup(const TokenIndex& index, const Token& token) {
  const auto it = index.find(token);
  return it == index.end() ? -1 : it->second;
}

struct SceneRecord {
  Token token, log, first_sample, last_sample;
  int64_t nbr_samples = 0;
  std::string name;
};
struct SampleRecord {
  Token token, scene, prev, next;
  int64_t timestamp = 0;  // us
};
struct KeyFrameRecord {  // a sample_data row with is_key_frame true
  Token token, sample, ego_pose, calibrated_sensor;
  int64_t timestamp = 0;  // us
  int64_t width = 0, height = 0;
  std::string filename;  // relative to the root
};
struct EgoPoseRecord {
  Token token;
  int64_t timestamp = 0;
  geometry::Rigid3 ego_to_global;
};
struct CalibratedSensorRecord {
  Token token, sensor;
  geometry::Rigid3 sensor_to_ego;
  std::optional<Eigen::Matrix3d> intrinsic;  // cameras
};
struct SensorRecord {
  Token token;
  std::string channel, modality;
};
struct LogRecord {
  Token token;
  std::string logfile, location;
};

// Row counts of a load, for the benchmark and the logs.
struct TableStats {
  int64_t sample_data_rows = 0, ego_pose_rows = 0, bytes = 0;
  double seconds = 0;
};

class NuscenesTables {
 public:
  // Reads <root>/<version>/*.json with `threads` parsing threads. Throws flexmap::Error (kInput)
  // naming the file for a missing table, malformed JSON (line and column), a field of the wrong
  // type, a duplicate token, or a sample_data row whose calibrated sensor is unknown.
  static NuscenesTables load(const std::string& root, const std::string& version, int threads = 2);

  std::vector<SceneRecord> scenes;
  std::vector<SampleRecord> samples;
  std::vector<KeyFrameRecord> key_frames;
  std::vector<EgoPoseRecord> ego_poses;
  std::vector<CalibratedSensorRecord> calibrated_sensors;
  std::vector<SensorRecord> sensors;
  std::vector<LogRecord> logs;
  std::string folder;  // <root>/<version>
  TableStats stats;

  // Row indices by token.
  TokenIndex scene_index, sample_index, ego_pose_index, calibrated_sensor_index, sensor_index, log_index;
  // sample -> its key frames (indices into key_frames), in file order.
  std::unordered_map<Token, std::vector<int64_t>, TokenHash> key_frames_of_sample;

  std::string table_path(const std::string& table) const { return folder + "/" + table + ".json"; }
};

}  // namespace flexmap::data::nuscenes
