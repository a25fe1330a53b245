// The split index: scenes in chain order, every problem collected (a sample without a configured
// channel, a broken prev / next chain, a split-list scene the tables lack), split lists.
#include <filesystem>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"
#include "support/catch.h"
#include "support/nuscenes_test_support.h"

using namespace flexmap;
using namespace flexmap::data::nuscenes;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kTrainScenes = {"synth-11-train-0000", "synth-11-train-0001"};

bool has_problem(const SplitIndex& index, const std::string& where, const std::string& what) {
  for (const auto& p : index.problems) {
    if (p.where.find(where) != std::string::npos && p.what.find(what) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("the split index follows each scene's chain and resolves every configured channel", "[data][nuscenes]") {
  const auto tables = NuscenesTables::load(testing::shared_small_copy(), "v1.0-synthetic");
  const auto index = index_split(tables, kTrainScenes, rig_channels());
  CHECK(index.problems.empty());
  CHECK(index.scene_lengths == std::vector<int64_t>{3, 3});
  CHECK(index.scene_locations == kTrainScenes);
  REQUIRE(index.samples.size() == 6);
  for (size_t i = 1; i < 3; ++i) CHECK(index.samples[i].timestamp > index.samples[i - 1].timestamp);
  for (const auto& s : index.samples) {
    REQUIRE(s.cameras.size() == 6);
    CHECK(s.cameras[3].channel == "CAM_BACK");
    CHECK(s.cameras[0].width == 56);
    CHECK(s.lidar_filename.find("LIDAR_TOP") != std::string::npos);
  }
}

TEST_CASE("the split index reports every problem, not just the first", "[data][nuscenes]") {
  const std::string root = testing::fresh_copy("nuscenes_problems");
  const std::string tables = root + "/v1.0-synthetic/";
  auto sample = testing::read_json_file(tables + "sample.json");
  auto sd = testing::read_json_file(tables + "sample_data.json");
  auto scene = testing::read_json_file(tables + "scene.json");
  // Scene 0: sample 1 loses its CAM_BACK key frame. Scene 1: its chain breaks after the first sample.
  const std::string first_of_1 = scene[1]["first_sample_token"];
  const std::string victim = scene[0]["first_sample_token"];
  std::string second_of_0;
  for (const auto& s : sample) {
    if (s["token"] == victim) second_of_0 = s["next"];
  }
  nlohmann::json kept = nlohmann::json::array();
  for (const auto& r : sd) {
    if (r["sample_token"] == second_of_0 && std::string(r["filename"]).find("/CAM_BACK/") != std::string::npos)
      continue;
    kept.push_back(r);
  }
  for (auto& s : sample) {
    if (s["token"] == first_of_1) s["next"] = std::string(32, 'e');
  }
  testing::write_json_file(tables + "sample_data.json", kept);
  testing::write_json_file(tables + "sample.json", sample);
  const auto t = NuscenesTables::load(root, "v1.0-synthetic");
  auto names = kTrainScenes;
  names.push_back("scene-0001");
  const auto index = index_split(t, names, rig_channels());
  CHECK(index.problems.size() == 3);
  CHECK(has_problem(index, "sample " + second_of_0, "has no CAM_BACK key frame"));
  CHECK(has_problem(index, "scene synth-11-train-0001", "reaches an unknown sample eeee"));
  CHECK(has_problem(index, "scene scene-0001", "is in the split list but not in"));
  CHECK(index.samples.empty());  // both scenes had a problem
  // Only the channels a configuration uses are required: without CAM_BACK, scene 0 is fine.
  const auto front = index_split(t, {kTrainScenes[0]}, {"CAM_FRONT"});
  CHECK(front.problems.empty());
  CHECK(front.samples.size() == 3);
  // The dataset refuses with the count and the first problems.
  auto options = testing::nuscenes_reader_options(testing::nuscenes_world_options(), root);
  CHECK_THROWS_WITH(NuscenesDataset(options, data::Split::kTrain, false),
                    Catch::Contains("2 problem(s)") && Catch::Contains("has no CAM_BACK key frame") &&
                        Catch::Contains("flexmap_prepare"));
  fs::remove_all(root);
}

TEST_CASE("chain problems: a loop, a wrong prev, a wrong count, an unknown pose or log", "[data][nuscenes]") {
  const std::string root = testing::fresh_copy("nuscenes_chain");
  const std::string tables = root + "/v1.0-synthetic/";
  auto sample = testing::read_json_file(tables + "sample.json");
  auto scene = testing::read_json_file(tables + "scene.json");
  auto sd = testing::read_json_file(tables + "sample_data.json");
  const std::string s0 = scene[0]["first_sample_token"];
  for (auto& s : sample) {
    if (s["token"] == s0) s["prev"] = std::string(32, 'b');  // scene 0: wrong prev of the first sample
  }
  scene[1]["nbr_samples"] = 4;                   // scene 1: wrong count
  scene[2]["log_token"] = std::string(32, 'c');  // scene 2 (val): unknown log
  for (auto& row : sd) {                         // the first val sample's CAM_FRONT key frame: an unknown ego pose
    if (row["sample_token"] == scene[2]["first_sample_token"] && row["is_key_frame"].get<bool>() &&
        row["filename"].get<std::string>().rfind("samples/CAM_FRONT/", 0) == 0) {
      row["ego_pose_token"] = std::string(32, 'd');
    }
  }
  testing::write_json_file(tables + "sample.json", sample);
  testing::write_json_file(tables + "scene.json", scene);
  testing::write_json_file(tables + "sample_data.json", sd);
  const auto t = NuscenesTables::load(root, "v1.0-synthetic");
  const auto index =
      index_split(t, {"synth-11-train-0000", "synth-11-train-0001", "synth-11-val-0000"}, rig_channels());
  CHECK(has_problem(index, "scene synth-11-train-0000", "has prev bbbb"));
  CHECK(has_problem(index, "scene synth-11-train-0001", "nbr_samples is 4 but its chain has 3"));
  CHECK(has_problem(index, "scene synth-11-val-0000", "names an unknown log cccc"));
  CHECK(has_problem(index, "sample ", "names an unknown ego pose dddd"));
  fs::remove_all(root);
}

TEST_CASE("split lists: the official nuScenes lists and their errors", "[data][nuscenes]") {
  const std::string file = testing::project_dir() + "/configs/splits/nuscenes.json";
  CHECK(read_split_list(file, "train").size() == 700);
  CHECK(read_split_list(file, "val").size() == 150);
  CHECK(read_split_list(file, "mini_train").size() == 8);
  CHECK(read_split_list(file, "mini_val").size() == 2);
  CHECK(read_split_list(file, "val").front() == "scene-0003");
  CHECK_THROWS_WITH(read_split_list(file, "trainval"),
                    Catch::Contains("no split 'trainval'") && Catch::Contains("mini_val"));
  CHECK_THROWS_WITH(read_split_list("/nonexistent/splits.json", "train"), Catch::Contains("data.nuscenes.split_file"));
}
