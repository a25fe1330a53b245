// Seeded mutation test of the nuScenes readers (docs/reliability.md): thousands of truncated,
// bit-flipped, cut, repeated and number-corrupted variants of the tables and of a map expansion
// file. Each variant ends in success or in a flexmap::Error that names the file: no crash, no
// hang, no other exception (the sanitizer run covers this test).
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/map_expansion.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"
#include "flexmap/data/nuscenes/tables.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "support/catch.h"
#include "support/mutation.h"
#include "support/nuscenes_test_support.h"

using namespace flexmap;
using namespace flexmap::data::nuscenes;
using testing::mutate;
using testing::read_bytes;
using testing::run_variant;
using testing::write_bytes;
namespace fs = std::filesystem;

TEST_CASE("seeded mutations of the nuScenes tables end in success or an error naming the file",
          "[data][nuscenes][mutation]") {
  const std::string root = testing::fresh_copy("nuscenes_mutation");
  const std::string folder = root + "/v1.0-synthetic/";
  const std::vector<std::string> tables = {"scene",  "sample",   "sample_data", "calibrated_sensor",
                                           "sensor", "ego_pose", "log"};
  std::map<std::string, std::string> originals;
  for (const auto& t : tables) originals[t] = read_bytes(folder + t + ".json");
  std::mt19937_64 rng(17);
  int ok = 0, refused = 0;
  const int kVariants = 2100;
  for (int i = 0; i < kVariants; ++i) {
    const std::string& table = tables[static_cast<size_t>(i) % tables.size()];
    write_bytes(folder + table + ".json", mutate(originals[table], rng));
    const int r = run_variant(table + ".json", [&] {
      const auto t = NuscenesTables::load(root, "v1.0-synthetic", 1 + i % 2);
      const auto index = index_split(t, {"synth-11-train-0000", "synth-11-train-0001"}, rig_channels());
      for (const auto& s : index.samples) CHECK(s.cameras.size() == 6);
    });
    (r ? ok : refused) += 1;
    write_bytes(folder + table + ".json", originals[table]);
  }
  INFO("loaded " << ok << ", refused " << refused);
  CHECK(refused > kVariants / 2);
  fs::remove_all(root);
}

TEST_CASE("seeded mutations of a map expansion file end in success or an error naming it",
          "[data][nuscenes][mutation]") {
  const auto world = testing::nuscenes_world_options();
  const data::synthetic::SyntheticDataset d(world, data::Split::kTrain);
  const auto scene = d.scene(0);
  const std::string dir = testing::temp_dir("map_mutation");
  const std::string original = data::synthetic::map_expansion_json(scene.network, "m").dump(1);
  const std::string path = dir + "/boston-seaport.json";
  const auto pose = d.ego_pose(scene, 1);
  std::mt19937_64 rng(29);
  int ok = 0, refused = 0;
  const int kVariants = 1000;
  for (int i = 0; i < kVariants; ++i) {
    write_bytes(path, mutate(original, rng));
    const int r = run_variant("boston-seaport.json", [&] {
      const auto map = LocationMap::load(path, 1 + i % 2);
      // The GT of the patch around the pose: bad geometry is an error naming the context.
      const Eigen::Vector2d c = pose.translation.head<2>();
      geometry::build_patch_elements(map.query({c - Eigen::Vector2d(90, 90), c + Eigen::Vector2d(90, 90)}), pose, 120.0,
                                     path);
    });
    (r ? ok : refused) += 1;
  }
  INFO("loaded " << ok << ", refused " << refused);
  CHECK(refused > kVariants / 2);
  fs::remove_all(dir);
}
