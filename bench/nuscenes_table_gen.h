#pragma once
// A generator of a nuScenes-shaped table set (scene, sample, sample_data, ego_pose, calibrated_sensor,
// sensor, log, map) for the benchmarks of the streaming nuScenes table reader. At scale 1 it has the row
// counts of v1.0-trainval (850 scenes, 34149 samples, 2631083 sample_data and ego_pose rows, 10200
// calibrated sensors, 68 logs, 4 maps) and the field layout of the real files: json.dump(..., indent=0),
// one field per line, floats as Python's repr writes them. Tokens are 32 lowercase hex digits,
// deterministic from the seed; as in nuScenes, an ego_pose has the token of its sample_data.
#include <cstdint>
#include <string>

namespace flexmap::bench {

struct TableGenSettings {
  std::string dir;  // output: <dir>/<version>/*.json (folders are created)
  std::string version = "v1.0-trainval";
  double scale = 1.0;  // 1.0 = the real counts; other scales multiply them (>= 1 scene)
  uint64_t seed = 1;
};

struct TableGenSummary {
  int64_t scenes = 0, samples = 0, sample_data = 0, ego_poses = 0, calibrated_sensors = 0;
  int64_t bytes = 0;  // all files together
};

// Writes the tables; throws std::runtime_error when a file cannot be written.
TableGenSummary generate_nuscenes_tables(const TableGenSettings& o);

}  // namespace flexmap::bench
