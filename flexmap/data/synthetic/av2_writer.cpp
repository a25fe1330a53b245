#include "flexmap/data/synthetic/av2_writer.h"

#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/io/arrow/arrow_writer.h"

namespace flexmap::data::synthetic {
namespace {

using io::arrow::Column;
using io::arrow::ColumnType;
using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

Json point_json(const Eigen::Vector2d& p) { return Json{{"x", p.x()}, {"y", p.y()}, {"z", 0.0}}; }

Json points_json(const Polyline& line) {
  Json out = Json::array();
  for (const auto& p : line) out.push_back(point_json(p));
  return out;
}

// `line` moved by `offset` (m) along its left normal (per vertex, from the neighbouring segments).
Polyline offset_line(const Polyline& line, double offset) {
  Polyline out;
  for (size_t i = 0; i < line.size(); ++i) {
    const Eigen::Vector2d a = line[i == 0 ? 0 : i - 1], b = line[i + 1 < line.size() ? i + 1 : i];
    const Eigen::Vector2d t = (b - a).normalized();
    out.push_back(line[i] + offset * Eigen::Vector2d(-t.y(), t.x()));
  }
  return out;
}

const char* mark_type(const Divider& d) {
  if (d.color == PaintColor::kYellow)
    return d.double_line ? "DOUBLE_SOLID_YELLOW" : d.dashed ? "DASHED_YELLOW" : "SOLID_YELLOW";
  return d.dashed ? "DASHED_WHITE" : "SOLID_WHITE";
}

// A pose table (sensor_name or timestamp_ns first, then qw qx qy qz tx_m ty_m tz_m).
void add_pose_columns(io::arrow::Table& t, const std::vector<geometry::Rigid3>& poses) {
  std::vector<double> c[7];
  for (const auto& p : poses) {
    const Eigen::Vector4d q = p.quaternion_wxyz();
    for (int k = 0; k < 4; ++k) c[k].push_back(q[k]);
    for (int k = 0; k < 3; ++k) c[4 + k].push_back(p.translation[k]);
  }
  const char* names[7] = {"qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m"};
  for (int k = 0; k < 7; ++k) t.add(io::arrow::Column::floats(names[k], io::arrow::ColumnType::kFloat64, c[k]));
}

// A small sweep: a 2 m grid of ground points within 20 m (ego frame; up_lidar at the ego origin).
io::arrow::Table sweep_table() {
  std::vector<double> x, y, z;
  std::vector<int64_t> intensity, laser, offset;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) {
      x.push_back(2.0 * i);
      y.push_back(2.0 * j);
      z.push_back(-1.8);
      intensity.push_back(10);
      laser.push_back(j + 10);
      offset.push_back((i + 10) * 1000);
    }
  }
  io::arrow::Table t;
  t.add(io::arrow::Column::floats("x", io::arrow::ColumnType::kFloat16, x))
      .add(io::arrow::Column::floats("y", io::arrow::ColumnType::kFloat16, y))
      .add(io::arrow::Column::floats("z", io::arrow::ColumnType::kFloat16, z))
      .add(io::arrow::Column::integers("intensity", io::arrow::ColumnType::kUInt8, intensity))
      .add(io::arrow::Column::integers("laser_number", io::arrow::ColumnType::kUInt8, laser))
      .add(io::arrow::Column::integers("offset_ns", io::arrow::ColumnType::kInt32, offset));
  return t;
}

constexpr int64_t kCameraDelayNs = 1000000;  // camera k fires k ms after the sweep

struct Av2Writer {
  const DataOptions& options;
  const Av2WriteOptions& write;
  const fs::path root;
  Json splits = {{"train", Json::array()}, {"val", Json::array()}};
  Av2WriteSummary summary;
  std::vector<int> params;
  const std::string sweep_bytes = io::arrow::serialize_arrow_file(sweep_table());

  void write_split(Split split) {
    const SyntheticDataset dataset(options, split);
    int64_t scenes = dataset.num_scenes();
    if (write.max_scenes >= 0) scenes = std::min(scenes, write.max_scenes);
    int64_t total = 0;
    for (int64_t s = 0; s < scenes; ++s) total += dataset.scenes().scene_length(s);
    ProgressSettings po;
    po.unit = "samples";
    Progress progress(std::string("av2 ") + split_name(split), total, po);
    if (!write.show_progress) progress.set_sink([](const std::string&, bool) {});
    for (int64_t s = 0; s < scenes; ++s) write_log(dataset, split, s, progress);
    progress.finish();
  }

  void write_log(const SyntheticDataset& dataset, Split split, int64_t s, Progress& progress) {
    const SyntheticScene scene = dataset.scene(s);
    char name[64];
    std::snprintf(name, sizeof(name), "synth-%lld-%s-%04lld", static_cast<long long>(options.synthetic().seed()),
                  split_name(split), static_cast<long long>(s));
    const std::string id = av2_log_id(name);
    splits[split_name(split)].push_back(id);
    const fs::path log = root / split_name(split) / id;
    write_file_atomic(
        (log / "map" /
         ("log_map_archive_" + id + "____SYN_city_" + std::to_string(options.synthetic().seed()) + ".json"))
            .string(),
        av2_map_json(scene.network).dump(1) + "\n");
    // Calibration: the rig at the written size, then up_lidar at the ego origin.
    const double k = static_cast<double>(write.image_scale);
    std::vector<std::string> names;
    std::vector<double> fx, fy, cx, cy, zero;
    std::vector<int64_t> width, height;
    std::vector<geometry::Rigid3> extrinsics;
    for (const auto& cam : scene.rig) {
      const geometry::Intrinsics in = cam.intrinsics.scaled(k, k);
      names.push_back(cam.name);
      fx.push_back(in.fx);
      fy.push_back(in.fy);
      cx.push_back(in.cx);
      cy.push_back(in.cy);
      zero.push_back(0.0);
      width.push_back(static_cast<int64_t>(std::llround(in.width)));
      height.push_back(static_cast<int64_t>(std::llround(in.height)));
      extrinsics.push_back(cam.cam_to_ego);
      fs::create_directories(log / "sensors" / "cameras" / cam.name);
    }
    io::arrow::Table intrinsics;
    intrinsics.add(io::arrow::Column::strings("sensor_name", names))
        .add(io::arrow::Column::floats("fx_px", io::arrow::ColumnType::kFloat64, fx))
        .add(io::arrow::Column::floats("fy_px", io::arrow::ColumnType::kFloat64, fy))
        .add(io::arrow::Column::floats("cx_px", io::arrow::ColumnType::kFloat64, cx))
        .add(io::arrow::Column::floats("cy_px", io::arrow::ColumnType::kFloat64, cy))
        .add(io::arrow::Column::floats("k1", io::arrow::ColumnType::kFloat64, zero))
        .add(io::arrow::Column::floats("k2", io::arrow::ColumnType::kFloat64, zero))
        .add(io::arrow::Column::floats("k3", io::arrow::ColumnType::kFloat64, zero))
        .add(io::arrow::Column::integers("height_px", io::arrow::ColumnType::kUInt16, height))
        .add(io::arrow::Column::integers("width_px", io::arrow::ColumnType::kUInt16, width));
    io::arrow::write_arrow_file((log / "calibration" / "intrinsics.feather").string(), intrinsics);
    names.push_back("up_lidar");
    extrinsics.push_back(geometry::Rigid3::identity());
    io::arrow::Table sensors;
    sensors.add(io::arrow::Column::strings("sensor_name", names));
    add_pose_columns(sensors, extrinsics);
    io::arrow::write_arrow_file((log / "calibration" / "egovehicle_SE3_sensor.feather").string(), sensors);
    // Samples: a sweep, the images, and a pose at the sweep and at every image timestamp.
    fs::create_directories(log / "sensors" / "lidar");
    std::vector<int64_t> pose_t;
    std::vector<geometry::Rigid3> poses;
    for (int64_t f = 0; f < dataset.scenes().scene_length(s); ++f) {
      const Sample sample = dataset.sample(scene, f);
      const int64_t t = sample.timestamp * 1000;
      write_file_atomic((log / "sensors" / "lidar" / (std::to_string(t) + ".feather")).string(), sweep_bytes);
      for (size_t c = 0; c < sample.views.size(); ++c) {
        const auto& view = sample.views[c];
        const int64_t tc = t + static_cast<int64_t>(c) * kCameraDelayNs;
        cv::Mat bgr, resized;
        cv::cvtColor(view.image, bgr, cv::COLOR_RGB2BGR);
        cv::resize(
            bgr, resized,
            cv::Size(bgr.cols * static_cast<int>(write.image_scale), bgr.rows * static_cast<int>(write.image_scale)), 0,
            0, cv::INTER_LINEAR);
        const fs::path file = log / "sensors" / "cameras" / view.name / (std::to_string(tc) + ".jpg");
        if (!cv::imwrite(file.string(), resized, params)) throw runtime_error(file.string(), "cannot write JPEG");
        ++summary.images;
        pose_t.push_back(tc);
        poses.push_back(sample.ego_to_global);
      }
      if (sample.views.empty()) {
        pose_t.push_back(t);
        poses.push_back(sample.ego_to_global);
      }
      ++summary.samples;
      progress.advance();
    }
    io::arrow::Table city;
    city.add(io::arrow::Column::integers("timestamp_ns", io::arrow::ColumnType::kInt64, pose_t));
    add_pose_columns(city, poses);
    io::arrow::write_arrow_file((log / "city_SE3_egovehicle.feather").string(), city);
    ++summary.logs;
  }
};

}  // namespace

std::string av2_log_id(const std::string& scene_name) {
  std::string t = nuscenes_token("av2/" + scene_name);
  for (size_t at : {20, 16, 12, 8}) t.insert(at, "-");
  return t;
}

Json av2_map_json(const RoadNetwork& network, double lane_width) {
  Json crossings = Json::object(), lanes = Json::object(), areas = Json::object();
  int64_t next_id = 1000;
  for (const auto& c : network.crossings) {
    const Polyline r = c.ring();
    const int64_t id = next_id++;
    crossings[std::to_string(id)] = {
        {"edge1", points_json({r[0], r[1]})}, {"edge2", points_json({r[3], r[2]})}, {"id", id}};
  }
  for (const auto& d : network.dividers) {
    const int64_t right = next_id++, left = next_id++;
    auto lane = [&](int64_t id, const Polyline& l, const Polyline& r, const Json& left_n, const Json& right_n,
                    const char* left_mark, const char* right_mark) {
      lanes[std::to_string(id)] = {{"id", id},
                                   {"is_intersection", false},
                                   {"lane_type", "VEHICLE"},
                                   {"left_lane_boundary", points_json(l)},
                                   {"left_lane_mark_type", left_mark},
                                   {"right_lane_boundary", points_json(r)},
                                   {"right_lane_mark_type", right_mark},
                                   {"successors", Json::array()},
                                   {"predecessors", Json::array()},
                                   {"right_neighbor_id", right_n},
                                   {"left_neighbor_id", left_n}};
    };
    // The lane to the divider's right has it as its left boundary; the lane to its left as its right one.
    lane(right, d.line, offset_line(d.line, -lane_width), left, nullptr, mark_type(d), "NONE");
    lane(left, offset_line(d.line, lane_width), d.line, nullptr, right, "NONE", mark_type(d));
  }
  for (const auto& s : network.surfaces) {
    const int64_t id = next_id++;
    areas[std::to_string(id)] = {{"area_boundary", points_json(s.polygon.exterior)}, {"id", id}};
  }
  return Json{{"pedestrian_crossings", crossings}, {"lane_segments", lanes}, {"drivable_areas", areas}};
}

Av2WriteSummary write_av2(const DataOptions& options, const Av2WriteOptions& write) {
  if (write.image_scale < 1) throw usage_error("the AV2 image scale must be >= 1");
  Av2Writer w{options, write, fs::path(write.root), {}, {}, {cv::IMWRITE_JPEG_QUALITY, write.jpeg_quality}};
  for (const Split split : {Split::kTrain, Split::kVal}) w.write_split(split);
  write_file_atomic((w.root / "splits.json").string(), w.splits.dump(1) + "\n");
  return w.summary;
}

}  // namespace flexmap::data::synthetic
