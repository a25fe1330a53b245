// The nuScenes table reader: tokens, streaming records, the tables kept, and its errors (missing
// table, truncated JSON with file and position, wrong field types, duplicate tokens).
#include <filesystem>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/table_reader.h"
#include "flexmap/data/nuscenes/tables.h"
#include "support/catch.h"
#include "support/nuscenes_test_support.h"

using namespace flexmap;
using namespace flexmap::data::nuscenes;
namespace fs = std::filesystem;

TEST_CASE("nuScenes tokens are 32 hex digits held in 128 bits", "[data][nuscenes]") {
  const auto t = Token::parse("0123456789abcdefFEDCBA9876543210");
  REQUIRE(t);
  CHECK(t->str() == "0123456789abcdeffedcba9876543210");
  CHECK(Token::parse("")->empty());
  CHECK_FALSE(Token::parse("0123"));
  CHECK_FALSE(Token::parse("0123456789abcdefFEDCBA987654321g"));
  CHECK(*Token::parse(t->str()) == *t);
  CHECK(*Token::parse("") != *t);
  // The map expansion's UUIDs: the same 128 bits, printed back with their dashes.
  const auto u = Token::parse("01234567-89ab-cdef-FEDC-BA9876543210");
  REQUIRE(u);
  CHECK(*u == *t);
  CHECK(u->str() == "01234567-89ab-cdef-fedc-ba9876543210");
  CHECK_FALSE(Token::parse("0123456789-ab-cdef-FEDC-BA9876543210"));
  CHECK_FALSE(Token::parse("01234567-89ab-cdef-FEDC-BA987654321x"));
}

TEST_CASE("the tables keep the camera and LIDAR_TOP key frames and the poses they use, not radars or sweeps",
          "[data][nuscenes]") {
  const auto t = NuscenesTables::load(testing::shared_small_copy(), "v1.0-synthetic", 2);
  CHECK(t.scenes.size() == 3);
  CHECK(t.samples.size() == 9);
  CHECK(t.sensors.size() == 12);        // 6 cameras, LIDAR_TOP, 5 radars
  CHECK(t.key_frames.size() == 9 * 7);  // the radars' key frames are read past
  CHECK(t.ego_poses.size() == 9 * 7);
  CHECK(t.stats.sample_data_rows == 9 * 12 + 3 * 2 * 39);  // key frames, and 39 sweeps between key frames
  for (const auto& s : t.samples) CHECK(t.key_frames_of_sample.at(s.token).size() == 7);
  int lidar = 0;
  for (const auto& s : t.sensors) lidar += s.channel == "LIDAR_TOP" && s.modality == "lidar";
  CHECK(lidar == 1);
  int radar = 0;
  for (const auto& s : t.sensors) radar += s.modality == "radar";
  CHECK(radar == 5);
  // One thread and two give the same rows.
  const auto one = NuscenesTables::load(testing::shared_small_copy(), "v1.0-synthetic", 1);
  REQUIRE(one.key_frames.size() == t.key_frames.size());
  for (size_t i = 0; i < t.key_frames.size(); ++i) CHECK(one.key_frames[i].token == t.key_frames[i].token);
}

TEST_CASE("sweeps and radar rows are read and dropped", "[data][nuscenes]") {
  const std::string root = testing::fresh_copy("nuscenes_sweeps");
  const std::string path = root + "/v1.0-synthetic/sample_data.json";
  auto sd = testing::read_json_file(path);
  auto sweep = sd[0];
  sweep["token"] = std::string(32, 'a');
  sweep["is_key_frame"] = false;
  sd.push_back(sweep);
  testing::write_json_file(path, sd);
  const auto t = NuscenesTables::load(root, "v1.0-synthetic");
  CHECK(t.stats.sample_data_rows == 9 * 12 + 3 * 2 * 39 + 1);  // the copy's radars and sweeps, one more sweep
  CHECK(t.key_frames.size() == 63);
  fs::remove_all(root);
}

TEST_CASE("table errors name the file and the position", "[data][nuscenes]") {
  SECTION("a missing table") {
    const std::string root = testing::fresh_copy("nuscenes_missing_table");
    fs::remove(root + "/v1.0-synthetic/ego_pose.json");
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("ego_pose.json") && Catch::Contains("missing table"));
  }
  SECTION("a missing table folder") {
    CHECK_THROWS_WITH(NuscenesTables::load(testing::shared_small_copy(), "v1.0-trainval"),
                      Catch::Contains("v1.0-trainval") && Catch::Contains("data.nuscenes.version"));
  }
  SECTION("truncated JSON") {
    const std::string root = testing::fresh_copy("nuscenes_truncated");
    const std::string path = root + "/v1.0-synthetic/sample_data.json";
    fs::resize_file(path, fs::file_size(path) / 2);
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("sample_data.json: line ") && Catch::Contains("column"));
  }
  SECTION("a field of the wrong type") {
    const std::string root = testing::fresh_copy("nuscenes_type");
    const std::string path = root + "/v1.0-synthetic/sample.json";
    auto s = testing::read_json_file(path);
    s[2]["timestamp"] = "soon";
    testing::write_json_file(path, s);
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("sample.json: line ") && Catch::Contains("record 2") &&
                          Catch::Contains("\"timestamp\": expected an integer, got string"));
  }
  SECTION("a malformed token") {
    const std::string root = testing::fresh_copy("nuscenes_token");
    const std::string path = root + "/v1.0-synthetic/scene.json";
    auto s = testing::read_json_file(path);
    s[1]["log_token"] = "not-a-token";
    testing::write_json_file(path, s);
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("scene.json") && Catch::Contains("'not-a-token' is not a token"));
  }
  SECTION("a missing field") {
    const std::string root = testing::fresh_copy("nuscenes_field");
    const std::string path = root + "/v1.0-synthetic/ego_pose.json";
    auto s = testing::read_json_file(path);
    s[5].erase("rotation");
    testing::write_json_file(path, s);
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("ego_pose.json") && Catch::Contains("record 5: missing field \"rotation\""));
  }
  SECTION("a duplicate token, in a small table and in a large one") {
    for (const char* table : {"sample", "sample_data", "ego_pose"}) {
      const std::string root = testing::fresh_copy(std::string("nuscenes_dup_") + table);
      const std::string path = root + "/v1.0-synthetic/" + table + ".json";
      auto s = testing::read_json_file(path);
      auto copy = s[3];
      s.push_back(copy);
      testing::write_json_file(path, s);
      CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                        Catch::Contains(std::string(table) + ".json") &&
                            Catch::Contains("duplicate token " + copy["token"].get<std::string>()));
    }
  }
  SECTION("not a list") {
    const std::string root = testing::fresh_copy("nuscenes_not_list");
    testing::write_json_file(root + "/v1.0-synthetic/log.json", nlohmann::json::object());
    CHECK_THROWS_WITH(NuscenesTables::load(root, "v1.0-synthetic"),
                      Catch::Contains("log.json: line 1, column 1: expected a list of records"));
  }
}
