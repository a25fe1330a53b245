#pragma once
// One Argoverse 2 sensor-dataset log (docs/datasets.md, Argoverse 2):
//   <log>/calibration/intrinsics.feather            per sensor_name: fx_px fy_px cx_px cy_px (k1..k3) width_px
//   height_px <log>/calibration/egovehicle_SE3_sensor.feather  per sensor_name: qw qx qy qz tx_m ty_m tz_m (sensor ->
//   ego) <log>/city_SE3_egovehicle.feather                per timestamp_ns: qw qx qy qz tx_m ty_m tz_m (ego -> city)
//   <log>/sensors/cameras/<camera>/<timestamp_ns>.jpg
//   <log>/sensors/lidar/<timestamp_ns>.feather       (the sweeps; only their timestamps are used)
//   <log>/map/log_map_archive_<...>.json            (map_archive.h)
// Calibration rows are looked up by sensor_name, never by position. Quaternions are (w, x, y, z);
// the camera frame is OpenCV's (x right, y down, z forward), the ego frame x forward, y left, z up.
// The distortion coefficients are not used (the GT pipeline and the model assume pinhole images).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/transform.h"
#include "flexmap/io/arrow/arrow_table.h"

namespace flexmap::data::av2 {

// The seven ring cameras, in the order of AV2's intrinsics file (the rig order of this project).
const std::vector<std::string>& ring_cameras();

// The ego poses of a log (city_SE3_egovehicle), sorted by time.
class PoseTrack {
 public:
  PoseTrack() = default;
  // From the table; throws naming its file for a missing column, a null, a bad quaternion, a
  // repeated or unsorted timestamp... (the rows are sorted first, repeats are errors).
  static PoseTrack from_table(const io::arrow::Table& table);

  // The ego -> city pose at `t_ns`: the exact pose, else the interpolation (translation linear,
  // rotation slerp) of the poses around it when the nearer of them is within `tolerance_ns`, else
  // the nearest pose when it is within the tolerance and t lies outside the track. Otherwise throws
  // flexmap::Error (kInput) naming the file, `t_ns` and the nearest pose's timestamp.
  geometry::Rigid3 at(int64_t t_ns, int64_t tolerance_ns) const;

  const std::vector<int64_t>& timestamps() const { return timestamps_; }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<int64_t> timestamps_;
  std::vector<geometry::Rigid3> poses_;
};

// The calibration of a log, by sensor name.
struct Calibration {
  std::string intrinsics_file, extrinsics_file;
  std::map<std::string, geometry::Intrinsics> intrinsics;  // at the native image size
  std::map<std::string, geometry::Rigid3> sensor_to_ego;

  static Calibration load(const std::string& log_dir);
  // The camera `name` at its native size; throws naming the file that lacks it.
  geometry::CameraModel camera(const std::string& name) const;
};

struct Av2Log {
  std::string id;        // the log id (its folder's name)
  std::string dir;       // the log folder
  std::string map_file;  // map/log_map_archive_*.json
  std::string city;      // from the map file's name (PIT, WDC, MIA, ATX, PAO, DTW), "" when it has none
  Calibration calibration;
  PoseTrack poses;
  std::vector<int64_t> lidar_timestamps;                         // sorted
  std::map<std::string, std::vector<int64_t>> image_timestamps;  // per requested camera, sorted

  // Reads the log at `dir` for `cameras`. Throws flexmap::Error (kInput) naming the file or folder:
  // a missing calibration, pose or map file (or more than one map archive), a requested camera
  // without calibration or without an image folder, a file name that is not a timestamp.
  static Av2Log load(const std::string& dir, const std::vector<std::string>& cameras);
};

// <log dir>/sensors/cameras/<camera>/<timestamp_ns>.jpg
std::string camera_image_path(const std::string& log_dir, const std::string& camera, int64_t timestamp_ns);

// The folder of log `log_id`: <root>/<folder>/<log_id> for the first folder of {split, train,
// val, test} that holds it (the official splits are disjoint); "" when none does.
std::string find_log_dir(const std::string& root, const std::string& split, const std::string& log_id);

// The timestamps named by the files `<timestamp_ns><extension>` of a folder, sorted. Throws naming
// the folder when it is missing and the file when its name is not a timestamp.
std::vector<int64_t> list_timestamps(const std::string& dir, const std::string& extension);

// The index of the timestamp of `sorted` nearest to t (-1 when empty); ties go to the earlier one.
int64_t nearest_index(const std::vector<int64_t>& sorted, int64_t t);

}  // namespace flexmap::data::av2
