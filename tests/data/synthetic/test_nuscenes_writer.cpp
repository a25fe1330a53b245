#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;
using flexmap::geometry::Rigid3;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json load(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in.good());
  return json::parse(in);
}

std::map<std::string, json> by_token(const json& table) {
  std::map<std::string, json> out;
  for (const auto& r : table) out[r.at("token").get<std::string>()] = r;
  return out;
}

}  // namespace

TEST_CASE("the nuScenes writer produces linked v1.0 tables with map expansion and JPEGs", "[data][synthetic]") {
  auto o = flexmap::testing::small_synthetic_options(5);
  o.synthetic().num_train_samples(3).num_val_samples(2).frames_per_scene(3);
  const std::string root = flexmap::testing::temp_dir("nuscenes_writer");
  NuscenesWriteSettings w;
  w.root = root;
  w.show_progress = false;
  w.image_width = 196;  // the rendered size (the reader's tests write 1600 x 900)
  w.image_height = 112;
  const auto summary = write_nuscenes(o, w);
  CHECK(summary.scenes == 2);
  CHECK(summary.samples == 5);
  CHECK(summary.images == 30);

  const fs::path tables = fs::path(root) / "v1.0-synthetic";
  const json scene = load(tables / "scene.json"), sample = load(tables / "sample.json"),
             sample_data = load(tables / "sample_data.json"), calib = load(tables / "calibrated_sensor.json"),
             sensor = load(tables / "sensor.json"), ego_pose = load(tables / "ego_pose.json"),
             log = load(tables / "log.json"), map = load(tables / "map.json");
  CHECK(scene.size() == 2);
  CHECK(sample.size() == 5);
  // Per sample 6 cameras, LIDAR_TOP and 5 radars; between key frames 5 sweeps of each camera
  // (12 Hz) and 9 of LIDAR_TOP (20 Hz): 5 x 12 + (2 + 1) x 39.
  CHECK(sample_data.size() == 177);
  CHECK(ego_pose.size() == 177);  // each at its own timestamp
  CHECK(calib.size() == 24);
  CHECK(sensor.size() == 12);
  CHECK(log.size() == 2);
  CHECK(map.size() == 2);
  for (const char* empty : {"category", "attribute", "visibility", "instance", "sample_annotation"}) {
    CHECK(load(tables / (std::string(empty) + ".json")).empty());
  }
  const json splits = load(fs::path(root) / "splits.json");
  CHECK(splits["train"] == json::array({"synth-5-train-0000"}));
  CHECK(splits["val"] == json::array({"synth-5-val-0000"}));

  const auto samples = by_token(sample), logs = by_token(log), calibs = by_token(calib), sensors = by_token(sensor),
             poses = by_token(ego_pose), scenes = by_token(scene);
  // Scene -> samples chain, log -> map location.
  for (const auto& s : scene) {
    int n = 0;
    std::string t = s["first_sample_token"];
    CHECK(samples.at(t)["prev"] == "");
    for (; !t.empty(); t = samples.at(t)["next"].get<std::string>()) {
      CHECK(samples.at(t)["scene_token"] == s["token"]);
      ++n;
    }
    CHECK(n == s["nbr_samples"].get<int>());
    const auto& l = logs.at(s["log_token"]);
    CHECK(fs::is_regular_file(fs::path(root) / "maps" / "expansion" / (l["location"].get<std::string>() + ".json")));
  }
  for (const auto& m : map) CHECK(fs::is_regular_file(fs::path(root) / m["filename"].get<std::string>()));

  // Sample data: links, image files and the on-the-fly images (JPEG error only).
  const SyntheticDataset train(o, Split::kTrain);
  const auto fly = train.sample(1);
  const auto scene_of_fly = train.scene(fly.scene);
  // The vehicle's position at the sample's LiDAR key frame.
  Eigen::Vector3d lidar_vehicle = Eigen::Vector3d::Constant(NAN);
  for (const auto& sd : sample_data) {
    const auto& channel =
        sensors.at(calibs.at(sd["calibrated_sensor_token"])["sensor_token"])["channel"].get<std::string>();
    if (channel != "LIDAR_TOP" || sd["sample_token"] != nuscenes_token("sample/" + fly.token) ||
        !sd["is_key_frame"].get<bool>())
      continue;
    CHECK(sd["timestamp"] == fly.timestamp);
    const auto& pose = poses.at(sd["ego_pose_token"]);
    lidar_vehicle = Eigen::Vector3d(pose["translation"][0], pose["translation"][1], pose["translation"][2]);
  }
  REQUIRE(lidar_vehicle.allFinite());
  int checked_images = 0, radars = 0, sweeps = 0;
  const auto by_sd = by_token(sample_data);
  for (const auto& sd : sample_data) {
    REQUIRE(samples.count(sd["sample_token"]) == 1);
    REQUIRE(poses.count(sd["ego_pose_token"]) == 1);
    REQUIRE(calibs.count(sd["calibrated_sensor_token"]) == 1);
    const auto channel =
        sensors.at(calibs.at(sd["calibrated_sensor_token"])["sensor_token"])["channel"].get<std::string>();
    // prev / next link the channel's rows in time order.
    if (sd["next"] != "") {
      const auto& next = by_sd.at(sd["next"]);
      CHECK(next["prev"] == sd["token"]);
      CHECK(next["timestamp"].get<int64_t>() > sd["timestamp"].get<int64_t>());
      CHECK(next["calibrated_sensor_token"] == sd["calibrated_sensor_token"]);
    }
    if (!sd["is_key_frame"].get<bool>()) {
      // A sweep: its file under sweeps/, before its sample's key frame of the channel.
      CHECK(sd["filename"].get<std::string>().rfind("sweeps/" + channel + "/", 0) == 0);
      CHECK(fs::is_regular_file(fs::path(root) / sd["filename"].get<std::string>()));
      CHECK(sd["timestamp"].get<int64_t>() < samples.at(sd["sample_token"])["timestamp"].get<int64_t>());
      CHECK(poses.at(sd["ego_pose_token"])["timestamp"] == sd["timestamp"]);
      ++sweeps;
      continue;
    }
    if (channel == "LIDAR_TOP") {
      // A .pcd.bin of 21 x 21 ground points, 5 float32 each; the ground is 1.84 m below the LiDAR.
      const auto path = fs::path(root) / sd["filename"].get<std::string>();
      CHECK(sd["filename"].get<std::string>().rfind("samples/LIDAR_TOP/", 0) == 0);
      CHECK(path.extension() == ".bin");
      REQUIRE(fs::file_size(path) == 21 * 21 * 5 * 4);
      std::ifstream in(path, std::ios::binary);
      float first[5];
      in.read(reinterpret_cast<char*>(first), sizeof(first));
      const auto lidar = Rigid3::from_lists(calibs.at(sd["calibrated_sensor_token"])["rotation"],
                                            calibs.at(sd["calibrated_sensor_token"])["translation"]);
      const Eigen::Vector3d ego = lidar.apply(Eigen::Vector3d(first[0], first[1], first[2]));
      CHECK(std::abs(ego.z()) < 1e-4);
      CHECK(std::abs(ego.x() + 20) < 1e-4);
      CHECK(sd["width"] == 0);
      continue;
    }
    if (channel.rfind("RADAR_", 0) == 0) {
      // An empty radar point cloud (.pcd v0.7, no points), not synchronised to the LiDAR.
      CHECK(sensors.at(calibs.at(sd["calibrated_sensor_token"])["sensor_token"])["modality"] == "radar");
      CHECK(sd["fileformat"] == "pcd");
      std::ifstream in(fs::path(root) / sd["filename"].get<std::string>());
      std::string first;
      std::getline(in, first);
      CHECK(first == "# .PCD v0.7 - Point Cloud Data file format");
      ++radars;
      continue;
    }
    CHECK(sd["width"] == 196);
    CHECK(sd["height"] == 112);
    CHECK(sd["filename"].get<std::string>().rfind("samples/" + channel + "/", 0) == 0);
    if (sd["sample_token"] == nuscenes_token("sample/" + fly.token)) {
      // Each camera fires at its own moment before the LiDAR key frame, from its own ego pose.
      const auto k = std::find_if(scene_of_fly.rig.begin(), scene_of_fly.rig.end(),
                                  [&](const auto& c) { return c.name == channel; }) -
                     scene_of_fly.rig.begin();
      const double offset = scene_of_fly.fire_offsets[static_cast<size_t>(k)];
      CHECK(offset < 0);
      CHECK(sd["timestamp"].get<int64_t>() == fly.timestamp + std::llround(offset * 1e6));
      const auto& pose = poses.at(sd["ego_pose_token"]);
      CHECK(pose["timestamp"] == sd["timestamp"]);
      const Eigen::Vector3d at(pose["translation"][0], pose["translation"][1], pose["translation"][2]);
      CHECK((at - lidar_vehicle).norm() > 0.5 * 3.0 * std::abs(offset));  // driven at 3 m/s or more
      cv::Mat img = cv::imread((fs::path(root) / sd["filename"].get<std::string>()).string(), cv::IMREAD_COLOR);
      REQUIRE(!img.empty());
      cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
      const auto it =
          std::find_if(fly.views.begin(), fly.views.end(), [&](const auto& v) { return v.name == channel; });
      REQUIRE(it != fly.views.end());
      cv::Mat diff;
      cv::absdiff(img, it->image, diff);
      CHECK(cv::mean(diff)[0] < 8.0);  // JPEG loses the pixel noise; another image differs by > 20
      ++checked_images;
    }
  }
  CHECK(checked_images == 6);
  CHECK(radars == 25);
  CHECK(sweeps == 117);

  // (The GT read back through the map expansion: test_nuscenes_dataset.cpp.)
  const auto& train_scene = scene[0]["name"] == "synth-5-train-0000" ? scene[0] : scene[1];
  const json expansion = load(fs::path(root) / "maps" / "expansion" /
                              (logs.at(train_scene["log_token"])["location"].get<std::string>() + ".json"));
  CHECK(expansion["version"] == "1.3");
  for (const char* layer : {"node", "line", "polygon", "road_segment", "lane", "road_divider", "lane_divider",
                            "ped_crossing", "drivable_area", "canvas_edge"}) {
    CHECK(expansion.contains(layer));
  }
  // Lanes tile their road: the lane areas of each road sum to the road polygon's area.
  const auto scene0 = train.scene(0);
  const auto polys = by_token(expansion["polygon"]);
  std::map<std::string, Eigen::Vector2d> nodes;
  for (const auto& n : expansion["node"]) nodes[n["token"]] = {n["x"].get<double>(), n["y"].get<double>()};
  double lane_area = 0, road_area = 0;
  for (const auto& l : expansion["lane"]) {
    flexmap::geometry::Polyline ring;
    for (const auto& t : polys.at(l["polygon_token"])["exterior_node_tokens"]) ring.push_back(nodes.at(t));
    lane_area += std::abs(flexmap::geometry::signed_area(ring));
  }
  for (const auto& s : scene0.network.surfaces) {
    if (!s.is_intersection) road_area += std::abs(flexmap::geometry::signed_area(s.polygon.exterior));
  }
  CHECK(lane_area == Approx(road_area).epsilon(1e-3));
  fs::remove_all(root);
}
