#include "flexmap/data/av2/log_reader.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include <Eigen/Geometry>

#include "flexmap/core/error.h"
#include "flexmap/io/arrow/arrow_reader.h"

namespace flexmap::data::av2 {

namespace fs = std::filesystem;

const std::vector<std::string>& ring_cameras() {
  static const std::vector<std::string> names = {"ring_front_center", "ring_front_left", "ring_front_right",
                                                 "ring_rear_left",    "ring_rear_right", "ring_side_left",
                                                 "ring_side_right"};
  return names;
}

namespace {

// sensor -> ego / ego -> city of row r of a pose table (qw qx qy qz tx_m ty_m tz_m).
geometry::Rigid3 pose_row(const io::arrow::Table& t, int64_t r, const std::string& context) {
  auto v = [&](const char* column) { return t.column(column).number(r, t.source()); };
  return geometry::Rigid3::from_quaternion(v("qw"), v("qx"), v("qy"), v("qz"),
                                           Eigen::Vector3d(v("tx_m"), v("ty_m"), v("tz_m")), context);
}

std::string ns_str(int64_t t) { return std::to_string(t) + " ns"; }

}  // namespace

PoseTrack PoseTrack::from_table(const io::arrow::Table& table) {
  PoseTrack track;
  track.source_ = table.source();
  const auto t = table.integers("timestamp_ns");
  std::vector<size_t> order(t.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t[a] < t[b]; });
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t r = order[k];
    if (k > 0 && t[r] == track.timestamps_.back()) {
      throw input_error(table.source(), "two poses at timestamp " + ns_str(t[r]));
    }
    if (t[r] < 0)
      throw input_error(table.source(), "row " + std::to_string(r) + ": a negative timestamp " + ns_str(t[r]));
    track.timestamps_.push_back(t[r]);
    track.poses_.push_back(pose_row(table, static_cast<int64_t>(r),
                                    table.source() + ": row " + std::to_string(r) + " (" + ns_str(t[r]) + ")"));
  }
  return track;
}

geometry::Rigid3 PoseTrack::at(int64_t t_ns, int64_t tolerance_ns) const {
  if (timestamps_.empty()) throw input_error(source_, "no poses, none at " + ns_str(t_ns));
  const auto it = std::lower_bound(timestamps_.begin(), timestamps_.end(), t_ns);
  const auto i = static_cast<size_t>(it - timestamps_.begin());
  if (it != timestamps_.end() && *it == t_ns) return poses_[i];
  const int64_t nearest = timestamps_[static_cast<size_t>(nearest_index(timestamps_, t_ns))];
  if (std::llabs(nearest - t_ns) > tolerance_ns) {
    throw input_error(source_, "no pose within " + ns_str(tolerance_ns) + " of " + ns_str(t_ns) +
                                   " (the nearest is at " + ns_str(nearest) + ")");
  }
  if (i == 0 || i == timestamps_.size()) return poses_[i == 0 ? 0 : i - 1];  // outside the track: the end pose
  const geometry::Rigid3& a = poses_[i - 1];
  const geometry::Rigid3& b = poses_[i];
  const double w =
      static_cast<double>(t_ns - timestamps_[i - 1]) / static_cast<double>(timestamps_[i] - timestamps_[i - 1]);
  geometry::Rigid3 p;
  p.rotation = Eigen::Quaterniond(a.rotation).slerp(w, Eigen::Quaterniond(b.rotation)).toRotationMatrix();
  p.translation = (1 - w) * a.translation + w * b.translation;
  return p;
}

Calibration Calibration::load(const std::string& log_dir) {
  Calibration c;
  c.intrinsics_file = log_dir + "/calibration/intrinsics.feather";
  c.extrinsics_file = log_dir + "/calibration/egovehicle_SE3_sensor.feather";
  const io::arrow::Table k = io::arrow::read_arrow_file(c.intrinsics_file);
  const auto names = k.strings("sensor_name");
  for (size_t r = 0; r < names.size(); ++r) {
    const auto row = static_cast<int64_t>(r);
    auto v = [&](const char* column) { return k.column(column).number(row, k.source()); };
    geometry::Intrinsics in;
    in.fx = v("fx_px");
    in.fy = v("fy_px");
    in.cx = v("cx_px");
    in.cy = v("cy_px");
    in.width = v("width_px");
    in.height = v("height_px");
    const std::string where = c.intrinsics_file + ": " + names[r];
    in.validate(where);
    if (!c.intrinsics.emplace(names[r], in).second) throw input_error(where, "appears twice");
  }
  const io::arrow::Table e = io::arrow::read_arrow_file(c.extrinsics_file);
  const auto sensors = e.strings("sensor_name");
  for (size_t r = 0; r < sensors.size(); ++r) {
    const std::string where = c.extrinsics_file + ": " + sensors[r];
    if (!c.sensor_to_ego.emplace(sensors[r], pose_row(e, static_cast<int64_t>(r), where)).second) {
      throw input_error(where, "appears twice");
    }
  }
  return c;
}

geometry::CameraModel Calibration::camera(const std::string& name) const {
  const auto k = intrinsics.find(name);
  if (k == intrinsics.end()) throw input_error(intrinsics_file, "no intrinsics for camera " + name);
  const auto e = sensor_to_ego.find(name);
  if (e == sensor_to_ego.end()) throw input_error(extrinsics_file, "no pose for camera " + name);
  return geometry::CameraModel{name, k->second, e->second};
}

std::vector<int64_t> list_timestamps(const std::string& dir, const std::string& extension) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw input_error(dir, "folder not found");
  std::vector<int64_t> out;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::directory_entry& entry = *it;
    const std::string name = entry.path().filename().string();
    if (name.size() <= extension.size() ||
        name.compare(name.size() - extension.size(), extension.size(), extension) != 0) {
      continue;
    }
    const std::string stem = name.substr(0, name.size() - extension.size());
    int64_t t = 0;
    const auto [stop, err] = std::from_chars(stem.data(), stem.data() + stem.size(), t);
    if (stem.empty() || stem[0] == '-' || err != std::errc() || stop != stem.data() + stem.size()) {
      throw input_error(entry.path().string(), "the file name is not a timestamp in ns");
    }
    out.push_back(t);
  }
  if (ec) throw input_error(dir, "cannot list the folder: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

int64_t nearest_index(const std::vector<int64_t>& sorted, int64_t t) {
  if (sorted.empty()) return -1;
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), t);
  if (it == sorted.begin()) return 0;
  if (it == sorted.end()) return static_cast<int64_t>(sorted.size()) - 1;
  const auto i = it - sorted.begin();
  return (*it - t) < (t - *(it - 1)) ? i : i - 1;
}

Av2Log Av2Log::load(const std::string& dir, const std::vector<std::string>& cameras) {
  Av2Log log;
  log.dir = dir;
  log.id = fs::path(dir).filename().string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw input_error(dir, "log folder not found");
  // The map archive: exactly one.
  const std::string map_dir = dir + "/map";
  std::vector<std::string> archives;
  if (fs::is_directory(map_dir, ec)) {
    for (fs::directory_iterator it(map_dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const fs::directory_entry& entry = *it;
      if (name.rfind("log_map_archive_", 0) == 0 && entry.path().extension() == ".json") {
        archives.push_back(entry.path().string());
      }
    }
  }
  if (archives.size() != 1) {
    throw input_error(map_dir, archives.empty() ? "no log_map_archive_*.json" : "more than one log_map_archive_*.json");
  }
  log.map_file = archives[0];
  const std::string stem = fs::path(log.map_file).stem().string();
  const size_t sep = stem.find("____"), tail = stem.rfind("_city_");
  if (sep != std::string::npos && tail != std::string::npos && tail > sep + 4)
    log.city = stem.substr(sep + 4, tail - sep - 4);

  log.calibration = Calibration::load(dir);
  log.poses = PoseTrack::from_table(io::arrow::read_arrow_file(dir + "/city_SE3_egovehicle.feather"));
  log.lidar_timestamps = list_timestamps(dir + "/sensors/lidar", ".feather");
  for (const auto& camera : cameras) {
    (void)log.calibration.camera(camera);
    log.image_timestamps[camera] = list_timestamps(dir + "/sensors/cameras/" + camera, ".jpg");
  }
  return log;
}

std::string camera_image_path(const std::string& log_dir, const std::string& camera, int64_t timestamp_ns) {
  return log_dir + "/sensors/cameras/" + camera + "/" + std::to_string(timestamp_ns) + ".jpg";
}

std::string find_log_dir(const std::string& root, const std::string& split, const std::string& log_id) {
  std::error_code ec;
  for (const std::string& folder : {split, std::string("train"), std::string("val"), std::string("test")}) {
    const std::string dir = root + "/" + folder + "/" + log_id;
    if (fs::is_directory(dir, ec)) return dir;
  }
  return "";
}

}  // namespace flexmap::data::av2
