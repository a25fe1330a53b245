#include "flexmap/data/synthetic/nuscenes_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/geometry/patch_frame.h"

namespace flexmap::data::synthetic {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Node / line / polygon records of one map, with tokens derived from the location.
class MapBuilder {
 public:
  explicit MapBuilder(std::string location) : location_(std::move(location)) {}

  // Map records carry UUIDs (8-4-4-4-12 hex digits), as in the real map expansion files.
  std::string token(const std::string& kind) {
    std::string t = nuscenes_token(location_ + "/" + kind + "/" + std::to_string(counter_++));
    for (size_t at : {20, 16, 12, 8}) t.insert(at, "-");
    return t;
  }
  std::vector<std::string> nodes(const Polyline& points) {
    std::vector<std::string> tokens;
    for (const auto& p : points) {
      const std::string t = token("node");
      node_.push_back({{"token", t}, {"x", p.x()}, {"y", p.y()}});
      tokens.push_back(t);
    }
    return tokens;
  }
  // A line; returns its token and (through `node_tokens`) the tokens of its nodes.
  std::string line(const Polyline& points, std::vector<std::string>* node_tokens = nullptr) {
    const std::string t = token("line");
    auto n = nodes(points);
    line_.push_back({{"token", t}, {"node_tokens", n}});
    if (node_tokens) *node_tokens = std::move(n);
    return t;
  }
  // A polygon without holes; a closed ring's repeated last point is dropped (nuScenes stores rings open).
  std::string polygon(Polyline ring) {
    if (ring.size() >= 2 && (ring.front() - ring.back()).norm() < 1e-9) ring.pop_back();
    const std::string t = token("polygon");
    polygon_.push_back({{"token", t}, {"exterior_node_tokens", nodes(ring)}, {"holes", json::array()}});
    return t;
  }
  json node_ = json::array(), line_ = json::array(), polygon_ = json::array();

 private:
  std::string location_;
  int64_t counter_ = 0;
};

const char* segment_type(const Divider& d) {
  if (d.color == PaintColor::kYellow)
    return d.double_line ? "DOUBLE_SOLID_YELLOW" : d.dashed ? "DASHED_YELLOW" : "SOLID_YELLOW";
  return d.dashed ? "DASHED_WHITE" : "SOLID_WHITE";
}

// The lane records of one road (left lanes, then right lanes, from the centre line outwards):
// each a polygon between two offset curves, with its from / to edge lines.
void add_lanes(MapBuilder& m, const Road& road, json& lane) {
  auto add_lane = [&](double a, double b) {
    Polyline ring = road.offset_curve(0, road.length(), a);
    const Polyline other = road.offset_curve(0, road.length(), b);
    ring.insert(ring.end(), other.rbegin(), other.rend());
    lane.push_back({{"token", m.token("lane")},
                    {"polygon_token", m.polygon(ring)},
                    {"lane_type", "CAR"},
                    {"from_edge_line_token", m.line({road.point(0, a), road.point(0, b)})},
                    {"to_edge_line_token", m.line({road.point(road.length(), a), road.point(road.length(), b)})},
                    {"left_lane_divider_segments", json::array()},
                    {"right_lane_divider_segments", json::array()}});
  };
  for (int k = 0; k < road.lanes_left; ++k) add_lane((k + 1) * road.lane_width, k * road.lane_width);
  for (int k = 0; k < road.lanes_right; ++k) add_lane(-k * road.lane_width, -(k + 1) * road.lane_width);
}

json matrix_json(const geometry::Intrinsics& k) {
  return json::array({json::array({k.fx, 0.0, k.cx}), json::array({0.0, k.fy, k.cy}), json::array({0.0, 0.0, 1.0})});
}

json quaternion_json(const geometry::Rigid3& r) {
  const Eigen::Vector4d q = r.quaternion_wxyz();
  return json::array({q[0], q[1], q[2], q[3]});
}

json vector_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

void write_json(const std::string& path, const json& value) { write_file_atomic(path, value.dump(1) + "\n"); }

geometry::Rigid3 lidar_to_ego() {
  return geometry::Rigid3::from_quaternion(kLidarRotation[0], kLidarRotation[1], kLidarRotation[2], kLidarRotation[3],
                                           {kLidarTranslation[0], kLidarTranslation[1], kLidarTranslation[2]});
}

// The reference frame (the reader's, geometry/patch_frame.h) in the vehicle's ego frame: the
// ground point under the LiDAR, turned by the LiDAR's yaw error (its yaw + 90 degrees). The poses
// are level, so it is the same for every sample.
geometry::Rigid3 reference_to_vehicle() {
  return geometry::lidar_patch_frame(geometry::Rigid3::identity(), lidar_to_ego());
}

// A small LIDAR_TOP point cloud (nuScenes .pcd.bin: float32 x, y, z, intensity, ring per point):
// a 2 m grid of ground points within 20 m, in the LiDAR frame.
std::string ground_point_cloud() {
  const geometry::Rigid3 ego_to_lidar = lidar_to_ego().inverse();
  std::string bytes;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) {
      const Eigen::Vector3d p = ego_to_lidar.apply(Eigen::Vector3d(2.0 * i, 2.0 * j, 0.0));
      const float v[5] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 10.0f,
                          static_cast<float>(j + 10)};
      bytes.append(reinterpret_cast<const char*>(v), sizeof(v));
    }
  }
  return bytes;
}

void write_drivable_mask(const RoadNetwork& network, const std::vector<double>& canvas_edge, const std::string& path) {
  constexpr double kResolution = 0.1;  // m / px, as the devkit's MapMask
  const int w = static_cast<int>(std::ceil(canvas_edge[0] / kResolution));
  const int h = static_cast<int>(std::ceil(canvas_edge[1] / kResolution));
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  for (const auto& s : network.surfaces) {
    std::vector<cv::Point> pts;
    // Row 0 is the map's top (largest y), as in the devkit's masks.
    for (const auto& p : s.polygon.exterior) {
      pts.emplace_back(static_cast<int>(std::lround(p.x() / kResolution * 16)),
                       static_cast<int>(std::lround((canvas_edge[1] - p.y()) / kResolution * 16)));
    }
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_8, 4);
  }
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  if (!cv::imwrite(path, mask)) throw runtime_error(path, "cannot write the drivable-area mask");
}

// Working state of write_nuscenes: the output folders, the tables being filled and the counts.
struct NuscenesWriter {
  NuscenesWriter(const DataOptions& options_, const NuscenesWriteSettings& write_)
      : options(options_),
        write(write_),
        root(write_.root),
        tables(root / write_.version),
        seed(std::to_string(options_.synthetic().seed())),
        params{cv::IMWRITE_JPEG_QUALITY, write_.jpeg_quality} {}

  const DataOptions& options;
  const NuscenesWriteSettings& write;
  const fs::path root;
  const fs::path tables;
  json scene_t = json::array(), sample_t = json::array(), sample_data_t = json::array(), calib_t = json::array(),
       sensor_t = json::array(), ego_pose_t = json::array(), log_t = json::array(), map_t = json::array();
  json splits = {{"train", json::array()}, {"val", json::array()}};
  NuscenesWriteSummary summary;
  const std::string seed;
  std::vector<std::string> channels;
  std::vector<int> params;

  // One split: the sensor records and image folders (first split only), then every scene, with progress.
  void write_split(const Split split) {
    const SyntheticDataset dataset(options, split);
    if (channels.empty()) {
      channels = dataset.camera_names();
      for (const auto& ch : channels) {
        sensor_t.push_back({{"token", nuscenes_token("sensor/" + ch)}, {"channel", ch}, {"modality", "camera"}});
        fs::create_directories(root / "samples" / ch);
      }
      sensor_t.push_back(
          {{"token", nuscenes_token("sensor/LIDAR_TOP")}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}});
      fs::create_directories(root / "samples" / "LIDAR_TOP");
    }
    int64_t scenes = dataset.num_scenes();
    if (write.max_scenes >= 0) scenes = std::min(scenes, write.max_scenes);
    int64_t total_frames = 0;
    for (int64_t s = 0; s < scenes; ++s)
      total_frames += std::min(dataset.frames_per_scene(), dataset.size() - s * dataset.frames_per_scene());
    ProgressSettings po;
    po.unit = "samples";
    Progress progress(std::string("nuscenes ") + split_name(split), total_frames, po);
    if (!write.show_progress) progress.set_sink([](const std::string&, bool) {});
    for (int64_t s = 0; s < scenes; ++s) write_scene(dataset, split, s, progress);
    progress.finish();
  }

  // One scene (its own log and map location): map files, log / map / calibration records, its
  // samples, then the scene record.
  void write_scene(const SyntheticDataset& dataset, const Split split, const int64_t s, Progress& progress) {
    const SyntheticScene scene = dataset.scene(s);
    char name_buf[64];
    std::snprintf(name_buf, sizeof(name_buf), "synth-%s-%s-%04lld", seed.c_str(), split_name(split),
                  static_cast<long long>(s));
    const std::string name = name_buf;
    splits[split_name(split)].push_back(name);
    const std::string log_token = nuscenes_token("log/" + name), scene_token = nuscenes_token("scene/" + name);
    write_scene_map(scene, name, log_token);
    const std::vector<std::string> calib_tokens = add_calibrations(scene, name);
    const int64_t frames = dataset.scenes().scene_length(s);
    std::vector<std::string> sample_tokens;
    for (int64_t f = 0; f < frames; ++f)
      sample_tokens.push_back(nuscenes_token("sample/" + dataset.token(dataset.scenes().scene_start(s) + f)));
    for (int64_t f = 0; f < frames; ++f) {
      write_sample(dataset, scene, f, frames, name, scene_token, sample_tokens, calib_tokens, progress);
    }
    scene_t.push_back({{"token", scene_token},
                       {"log_token", log_token},
                       {"nbr_samples", frames},
                       {"first_sample_token", frames > 0 ? sample_tokens.front() : ""},
                       {"last_sample_token", frames > 0 ? sample_tokens.back() : ""},
                       {"name", name},
                       {"description", "synthetic drive, seed " + seed + ", split " + split_name(split)}});
    ++summary.scenes;
  }

  // The scene's map: expansion JSON and drivable-area mask files, and its log and map records.
  void write_scene_map(const SyntheticScene& scene, const std::string& name, const std::string& log_token) {
    const std::string map_token = nuscenes_token("map/" + name);
    const json expansion = map_expansion_json(scene.network, name);
    write_json((root / "maps" / "expansion" / (name + ".json")).string(), expansion);
    const std::string mask_file = "maps/" + map_token + ".png";
    write_drivable_mask(scene.network, expansion["canvas_edge"].get<std::vector<double>>(),
                        (root / mask_file).string());
    log_t.push_back({{"token", log_token},
                     {"logfile", name},
                     {"vehicle", "synthetic"},
                     {"date_captured", "2020-09-13"},
                     {"location", name}});
    map_t.push_back(
        {{"token", map_token}, {"log_tokens", {log_token}}, {"category", "semantic_prior"}, {"filename", mask_file}});
  }

  // The calibrated_sensor records of the scene's rig (camera -> vehicle ego, intrinsics at the
  // output size) and of LIDAR_TOP; returns their tokens (rig order, then LIDAR_TOP).
  std::vector<std::string> add_calibrations(const SyntheticScene& scene, const std::string& name) {
    std::vector<std::string> calib_tokens;
    for (const auto& cam : scene.rig) {
      const std::string t = nuscenes_token("calibrated_sensor/" + name + "/" + cam.name);
      calib_tokens.push_back(t);
      const geometry::Rigid3 cam_to_vehicle = reference_to_vehicle() * cam.cam_to_ego;
      calib_t.push_back({{"token", t},
                         {"sensor_token", nuscenes_token("sensor/" + cam.name)},
                         {"translation", vector_json(cam_to_vehicle.translation)},
                         {"rotation", quaternion_json(cam_to_vehicle)},
                         {"camera_intrinsic", matrix_json(cam.intrinsics.scaled(sx(), sy()))}});
    }
    const std::string t = nuscenes_token("calibrated_sensor/" + name + "/LIDAR_TOP");
    calib_tokens.push_back(t);
    calib_t.push_back({{"token", t},
                       {"sensor_token", nuscenes_token("sensor/LIDAR_TOP")},
                       {"translation", vector_json(lidar_to_ego().translation)},
                       {"rotation", quaternion_json(lidar_to_ego())},
                       {"camera_intrinsic", json::array()}});
    return calib_tokens;
  }
  double sx() const { return static_cast<double>(write.image_width) / static_cast<double>(options.image_size()[1]); }
  double sy() const { return static_cast<double>(write.image_height) / static_cast<double>(options.image_size()[0]); }

  // Frame f of the scene (of `frames`): its sample record, and per view the JPEG file and the
  // ego_pose and sample_data records.
  void write_sample(const SyntheticDataset& dataset, const SyntheticScene& scene, const int64_t f, const int64_t frames,
                    const std::string& name, const std::string& scene_token,
                    const std::vector<std::string>& sample_tokens, const std::vector<std::string>& calib_tokens,
                    Progress& progress) {
    const auto sample = dataset.sample(scene, f);
    const auto& tok = sample_tokens[static_cast<size_t>(f)];
    sample_t.push_back({{"token", tok},
                        {"timestamp", sample.timestamp},
                        {"scene_token", scene_token},
                        {"prev", f > 0 ? sample_tokens[static_cast<size_t>(f - 1)] : ""},
                        {"next", f + 1 < frames ? sample_tokens[static_cast<size_t>(f + 1)] : ""}});
    // The vehicle's ego pose (one for every sensor: the synthetic sensors fire together).
    const geometry::Rigid3 vehicle_to_global = sample.ego_to_global * reference_to_vehicle().inverse();
    auto sd_token = [&](const std::string& channel, int64_t frame) {
      return nuscenes_token("sample_data/" + name + "/" + channel + "/" + std::to_string(frame));
    };
    // One key-frame sample_data row (and its ego pose) of `channel`.
    auto add_sample_data = [&](const std::string& channel, const std::string& calib, const std::string& file,
                               const char* format, int64_t width, int64_t height) {
      const std::string sd = sd_token(channel, f);
      ego_pose_t.push_back({{"token", sd},
                            {"timestamp", sample.timestamp},
                            {"rotation", quaternion_json(vehicle_to_global)},
                            {"translation", vector_json(vehicle_to_global.translation)}});
      sample_data_t.push_back({{"token", sd},
                               {"sample_token", tok},
                               {"ego_pose_token", sd},
                               {"calibrated_sensor_token", calib},
                               {"timestamp", sample.timestamp},
                               {"fileformat", format},
                               {"is_key_frame", true},
                               {"height", height},
                               {"width", width},
                               {"filename", file},
                               {"prev", f > 0 ? sd_token(channel, f - 1) : ""},
                               {"next", f + 1 < frames ? sd_token(channel, f + 1) : ""}});
    };
    for (size_t v = 0; v < sample.views.size(); ++v) {
      const auto& view = sample.views[v];
      const std::string file =
          "samples/" + view.name + "/" + name + "__" + view.name + "__" + std::to_string(sample.timestamp) + ".jpg";
      cv::Mat bgr, resized;
      cv::cvtColor(view.image, bgr, cv::COLOR_RGB2BGR);
      cv::resize(bgr, resized, cv::Size(static_cast<int>(write.image_width), static_cast<int>(write.image_height)), 0,
                 0, cv::INTER_LINEAR);
      if (!cv::imwrite((root / file).string(), resized, params))
        throw runtime_error((root / file).string(), "cannot write JPEG");
      add_sample_data(view.name, calib_tokens[v], file, "jpg", write.image_width, write.image_height);
      ++summary.images;
    }
    const std::string lidar_file =
        "samples/LIDAR_TOP/" + name + "__LIDAR_TOP__" + std::to_string(sample.timestamp) + ".pcd.bin";
    write_file_atomic((root / lidar_file).string(), ground_point_cloud());
    add_sample_data("LIDAR_TOP", calib_tokens.back(), lidar_file, "pcd", 0, 0);
    ++summary.samples;
    progress.advance();
  }

  // The v1.0 tables (the annotation tables empty) and splits.json.
  void write_tables() const {
    write_json((tables / "scene.json").string(), scene_t);
    write_json((tables / "sample.json").string(), sample_t);
    write_json((tables / "sample_data.json").string(), sample_data_t);
    write_json((tables / "calibrated_sensor.json").string(), calib_t);
    write_json((tables / "sensor.json").string(), sensor_t);
    write_json((tables / "ego_pose.json").string(), ego_pose_t);
    write_json((tables / "log.json").string(), log_t);
    write_json((tables / "map.json").string(), map_t);
    for (const char* empty : {"category", "attribute", "visibility", "instance", "sample_annotation"}) {
      write_json((tables / (std::string(empty) + ".json")).string(), json::array());
    }
    write_json((root / "splits.json").string(), splits);
  }
};

}  // namespace

std::string nuscenes_token(const std::string& key) {
  uint64_t a = 0xcbf29ce484222325ull, b = 0x84222325cbf29ce4ull;
  for (unsigned char c : key) {
    a = (a ^ c) * 0x100000001b3ull;
    b = splitmix64(b ^ c);
  }
  char buf[33];
  std::snprintf(buf, sizeof(buf), "%016llx%016llx", static_cast<unsigned long long>(splitmix64(a)),
                static_cast<unsigned long long>(b));
  return buf;
}

json map_expansion_json(const RoadNetwork& network, const std::string& location) {
  MapBuilder m(location);
  json road_segment = json::array(), lane = json::array(), road_divider = json::array(), lane_divider = json::array(),
       ped_crossing = json::array();
  const std::string drivable_token = m.token("drivable_area");
  std::vector<std::string> surface_polygons, road_segment_of_road(network.roads.size());
  for (const auto& s : network.surfaces) {
    const std::string poly = m.polygon(s.polygon.exterior);
    surface_polygons.push_back(poly);
    const std::string t = m.token("road_segment");
    road_segment.push_back({{"token", t},
                            {"polygon_token", poly},
                            {"is_intersection", s.is_intersection},
                            {"drivable_area_token", drivable_token}});
    if (!s.is_intersection && road_segment_of_road[static_cast<size_t>(s.road)].empty()) {
      road_segment_of_road[static_cast<size_t>(s.road)] = t;
    }
  }
  for (const auto& road : network.roads) add_lanes(m, road, lane);
  for (const auto& d : network.dividers) {
    std::vector<std::string> node_tokens;
    const std::string line = m.line(d.line, &node_tokens);
    if (d.kind == DividerKind::kRoad) {
      road_divider.push_back({{"token", m.token("road_divider")},
                              {"line_token", line},
                              {"road_segment_token", road_segment_of_road[static_cast<size_t>(d.road)]}});
    } else {
      json segments = json::array();
      for (const auto& n : node_tokens) segments.push_back({{"node_token", n}, {"segment_type", segment_type(d)}});
      lane_divider.push_back(
          {{"token", m.token("lane_divider")}, {"line_token", line}, {"lane_divider_segments", segments}});
    }
  }
  for (const auto& c : network.crossings) {
    ped_crossing.push_back({{"token", m.token("ped_crossing")},
                            {"polygon_token", m.polygon(c.ring())},
                            {"road_segment_token", road_segment_of_road[static_cast<size_t>(c.road)]}});
  }
  json out;
  out["version"] = "1.3";
  out["canvas_edge"] = {std::ceil(network.max_corner.x() + 100.0), std::ceil(network.max_corner.y() + 100.0)};
  out["node"] = m.node_;
  out["line"] = m.line_;
  out["polygon"] = m.polygon_;
  out["road_segment"] = road_segment;
  out["lane"] = lane;
  out["road_divider"] = road_divider;
  out["lane_divider"] = lane_divider;
  out["ped_crossing"] = ped_crossing;
  out["drivable_area"] = json::array({{{"token", drivable_token}, {"polygon_tokens", surface_polygons}}});
  for (const char* empty : {"road_block", "walkway", "stop_line", "carpark_area", "traffic_light", "lane_connector"}) {
    out[empty] = json::array();
  }
  out["arcline_path_3"] = json::object();
  out["connectivity"] = json::object();
  return out;
}

NuscenesWriteSummary write_nuscenes(const DataOptions& options, const NuscenesWriteSettings& write) {
  if (write.root.empty()) throw usage_error("the nuScenes output folder is empty");
  if (write.image_width < 1 || write.image_height < 1 || write.image_width > 8192 || write.image_height > 8192) {
    throw usage_error("the nuScenes image size must be within 1 .. 8192 px");
  }
  NuscenesWriter w(options, write);
  fs::create_directories(w.tables);
  fs::create_directories(w.root / "maps" / "expansion");
  for (const Split split : {Split::kTrain, Split::kVal}) w.write_split(split);
  w.write_tables();
  return w.summary;
}

}  // namespace flexmap::data::synthetic
