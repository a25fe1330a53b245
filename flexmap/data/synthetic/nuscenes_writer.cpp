#include "flexmap/data/synthetic/nuscenes_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iterator>
#include <map>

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

// The five radars of the real car (approximate calibrations: x, y, z in the vehicle frame, m, and
// yaw, deg). They are not synchronised to the LiDAR: each key frame is taken `offset_ms` from it.
struct Radar {
  const char* channel;
  double x, y, z, yaw_deg, offset_ms;
};
constexpr Radar kRadars[] = {{"RADAR_FRONT", 3.41, 0.0, 0.50, 0.0, -3.0},
                             {"RADAR_FRONT_LEFT", 2.42, 0.80, 0.78, 90.0, 21.0},
                             {"RADAR_FRONT_RIGHT", 2.42, -0.80, 0.78, -90.0, -31.0},
                             {"RADAR_BACK_LEFT", -0.56, 0.63, 0.53, 178.0, 12.0},
                             {"RADAR_BACK_RIGHT", -0.56, -0.63, 0.53, -178.0, -17.0}};

// An empty radar point cloud in nuScenes' .pcd format (v0.7 header, binary data, no points): the
// project does not read radar, but a tool that opens it finds a valid file.
std::string empty_radar_pcd() {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
         "FIELDS x y z dyn_prop id rcs vx vy vx_comp vy_comp is_quality_valid ambig_state x_rms y_rms "
         "invalid_state pdh0 vx_rms vy_rms\n"
         "SIZE 4 4 4 1 2 4 4 4 4 4 1 1 1 1 1 1 1 1\nTYPE F F F I I F F F F F I I I I I I I I\n"
         "COUNT 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\nWIDTH 0\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\n"
         "DATA binary\n";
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
  std::map<std::string, std::vector<json>> scene_rows;  // the scene's sample_data rows per channel, in time order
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
        fs::create_directories(root / "sweeps" / ch);
      }
      sensor_t.push_back(
          {{"token", nuscenes_token("sensor/LIDAR_TOP")}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}});
      fs::create_directories(root / "samples" / "LIDAR_TOP");
      fs::create_directories(root / "sweeps" / "LIDAR_TOP");
      for (const Radar& r : kRadars) {
        sensor_t.push_back({{"token", nuscenes_token(std::string("sensor/") + r.channel)},
                            {"channel", r.channel},
                            {"modality", "radar"}});
        fs::create_directories(root / "samples" / r.channel);
      }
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
    // Each channel's rows (key frames and sweeps) in time order, linked by prev / next.
    for (auto& [channel, rows] : scene_rows) {
      for (size_t i = 0; i < rows.size(); ++i) {
        rows[i]["prev"] = i > 0 ? rows[i - 1]["token"] : json("");
        rows[i]["next"] = i + 1 < rows.size() ? rows[i + 1]["token"] : json("");
      }
      for (json& row : rows) sample_data_t.push_back(std::move(row));
    }
    scene_rows.clear();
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
  // output size), of LIDAR_TOP and of the radars; returns their tokens (rig order, LIDAR_TOP, kRadars order).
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
    for (const Radar& r : kRadars) {
      const std::string rt = nuscenes_token("calibrated_sensor/" + name + "/" + r.channel);
      calib_tokens.push_back(rt);
      const geometry::Rigid3 radar = geometry::Rigid3::from_yaw(r.yaw_deg * M_PI / 180.0, {r.x, r.y, r.z});
      calib_t.push_back({{"token", rt},
                         {"sensor_token", nuscenes_token(std::string("sensor/") + r.channel)},
                         {"translation", vector_json(radar.translation)},
                         {"rotation", quaternion_json(radar)},
                         {"camera_intrinsic", json::array()}});
    }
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
    // Each sensor's own ego pose, at its own timestamp: the cameras fire before the LiDAR key frame
    // (SyntheticScene::fire_offsets), from the vehicle's pose of that moment.
    const geometry::Rigid3 to_vehicle = reference_to_vehicle().inverse();
    // One sample_data row (and its ego pose) of `channel`, taken at `timestamp` from the reference
    // frame `reference_to_global` of that moment: a key frame, or sweep number `sweep` (>= 1) before it.
    // prev / next are set once the scene is written.
    auto add_sample_data = [&](const std::string& channel, const std::string& calib, const std::string& file,
                               const char* format, int64_t width, int64_t height, int64_t timestamp,
                               const geometry::Rigid3& reference_to_global, int sweep = 0) {
      const std::string sd = nuscenes_token("sample_data/" + name + "/" + channel + "/" + std::to_string(f) +
                                            (sweep > 0 ? "/sweep/" + std::to_string(sweep) : ""));
      const geometry::Rigid3 vehicle_to_global = reference_to_global * to_vehicle;
      ego_pose_t.push_back({{"token", sd},
                            {"timestamp", timestamp},
                            {"rotation", quaternion_json(vehicle_to_global)},
                            {"translation", vector_json(vehicle_to_global.translation)}});
      scene_rows[channel].push_back({{"token", sd},
                                     {"sample_token", tok},
                                     {"ego_pose_token", sd},
                                     {"calibrated_sensor_token", calib},
                                     {"timestamp", timestamp},
                                     {"fileformat", format},
                                     {"is_key_frame", sweep == 0},
                                     {"height", height},
                                     {"width", width},
                                     {"filename", file}});
    };
    // The sweeps since the previous key frame (they belong to this sample): every camera at 12 Hz
    // from its previous key frame, LIDAR_TOP at 20 Hz; the ego pose of each moment. A camera sweep's
    // image is this key frame's at 1/8 of the size (not rendered at the sweep's moment).
    const double dt = options.synthetic().frame_interval(), now = static_cast<double>(f) * dt;
    auto sweeps = [&](const std::string& channel, double offset, double hz,
                      const std::function<std::string(int64_t)>& file, const char* format, int64_t width,
                      int64_t height, const std::string& calib) {
      if (f == 0) return;
      int k = 1;
      for (double t = now - dt + offset + 1.0 / hz; t < now + offset - 1e-6; t = now - dt + offset + ++k / hz) {
        const int64_t ts = sample.timestamp - std::llround((now - t) * 1e6);
        add_sample_data(channel, calib, file(ts), format, width, height, ts,
                        ego_pose(scene.network.roads[0], scene.trajectory, t), k);
      }
    };
    const cv::Size sweep_size(std::max<int>(1, static_cast<int>(write.image_width / 8)),
                              std::max<int>(1, static_cast<int>(write.image_height / 8)));
    for (size_t v = 0; v < sample.views.size(); ++v) {
      const auto& view = sample.views[v];
      cv::Mat bgr, small;
      cv::cvtColor(view.image, bgr, cv::COLOR_RGB2BGR);
      cv::resize(bgr, small, sweep_size, 0, 0, cv::INTER_AREA);
      sweeps(
          view.name, scene.fire_offsets[v], 12.0,
          [&](int64_t ts) {
            const std::string file =
                "sweeps/" + view.name + "/" + name + "__" + view.name + "__" + std::to_string(ts) + ".jpg";
            if (!cv::imwrite((root / file).string(), small, params))
              throw runtime_error((root / file).string(), "cannot write JPEG");
            return file;
          },
          "jpg", sweep_size.width, sweep_size.height, calib_tokens[v]);
    }
    sweeps(
        "LIDAR_TOP", 0.0, 20.0,
        [&](int64_t ts) {
          const std::string file = "sweeps/LIDAR_TOP/" + name + "__LIDAR_TOP__" + std::to_string(ts) + ".pcd.bin";
          write_file_atomic((root / file).string(), ground_point_cloud());
          return file;
        },
        "pcd", 0, 0, calib_tokens[scene.rig.size()]);
    for (size_t v = 0; v < sample.views.size(); ++v) {
      const auto& view = sample.views[v];
      const int64_t fired = sample.timestamp + std::llround(scene.fire_offsets[v] * 1e6);
      const std::string file =
          "samples/" + view.name + "/" + name + "__" + view.name + "__" + std::to_string(fired) + ".jpg";
      cv::Mat bgr, resized;
      cv::cvtColor(view.image, bgr, cv::COLOR_RGB2BGR);
      cv::resize(bgr, resized, cv::Size(static_cast<int>(write.image_width), static_cast<int>(write.image_height)), 0,
                 0, cv::INTER_LINEAR);
      if (!cv::imwrite((root / file).string(), resized, params))
        throw runtime_error((root / file).string(), "cannot write JPEG");
      add_sample_data(view.name, calib_tokens[v], file, "jpg", write.image_width, write.image_height, fired,
                      view.ego_to_global);
      ++summary.images;
    }
    const std::string lidar_file =
        "samples/LIDAR_TOP/" + name + "__LIDAR_TOP__" + std::to_string(sample.timestamp) + ".pcd.bin";
    write_file_atomic((root / lidar_file).string(), ground_point_cloud());
    const size_t lidar = scene.rig.size();
    add_sample_data("LIDAR_TOP", calib_tokens[lidar], lidar_file, "pcd", 0, 0, sample.timestamp, sample.ego_to_global);
    for (size_t r = 0; r < std::size(kRadars); ++r) {
      const Radar& radar = kRadars[r];
      const int64_t t = sample.timestamp + std::llround(radar.offset_ms * 1e3);
      const std::string file = std::string("samples/") + radar.channel + "/" + name + "__" + radar.channel + "__" +
                               std::to_string(t) + ".pcd";
      write_file_atomic((root / file).string(), empty_radar_pcd());
      const double time = static_cast<double>(f) * options.synthetic().frame_interval() + radar.offset_ms * 1e-3;
      add_sample_data(radar.channel, calib_tokens[lidar + 1 + r], file, "pcd", 0, 0, t,
                      ego_pose(scene.network.roads[0], scene.trajectory, time));
    }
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
