// The map expansion reader: MapTR's three classes (dividers from road_divider and lane_divider,
// crossings from ped_crossing, road surfaces from road_segment and lane; not drivable_area or
// road_block), polygon holes, version >= 1.3, the missing-file and bad-reference errors, the query.
#include <filesystem>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/map_expansion.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "support/catch.h"
#include "support/nuscenes_test_support.h"

using namespace flexmap;
using namespace flexmap::data::nuscenes;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string tok(int i) {
  char buf[33];
  std::snprintf(buf, sizeof(buf), "%032x", i);
  return buf;
}

// A hand-made map: 4 nodes of a square, one with a hole, lines and layers of every kind.
json small_map(const std::string& version) {
  json m;
  m["version"] = version;
  m["node"] = json::array();
  const double xy[][2] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {4, 4}, {6, 4}, {6, 6}, {4, 6}, {20, 0}, {30, 0}};
  for (int i = 0; i < 10; ++i) m["node"].push_back({{"token", tok(i)}, {"x", xy[i][0]}, {"y", xy[i][1]}});
  m["line"] = json::array({{{"token", tok(100)}, {"node_tokens", {tok(8), tok(9)}}},
                           {{"token", tok(101)}, {"node_tokens", {tok(0), tok(1)}}}});
  m["polygon"] = json::array(
      {{{"token", tok(200)},
        {"exterior_node_tokens", {tok(0), tok(1), tok(2), tok(3)}},
        {"holes", json::array({{{"node_tokens", {tok(4), tok(5), tok(6), tok(7)}}}})}},
       {{"token", tok(201)}, {"exterior_node_tokens", {tok(1), tok(8), tok(2)}}, {"holes", json::array()}}});
  m["road_segment"] = json::array({{{"token", tok(300)}, {"polygon_token", tok(200)}}});
  m["lane"] = json::array({{{"token", tok(301)}, {"polygon_token", tok(201)}}});
  m["ped_crossing"] = json::array({{{"token", tok(302)}, {"polygon_token", tok(201)}}});
  m["road_divider"] = json::array({{{"token", tok(303)}, {"line_token", tok(100)}}});
  m["lane_divider"] = json::array({{{"token", tok(304)}, {"line_token", tok(101)}}});
  m["drivable_area"] = json::array({{{"token", tok(305)}, {"polygon_tokens", {tok(201)}}}});
  m["road_block"] = json::array({{{"token", tok(306)}, {"polygon_token", tok(200)}}});
  m["canvas_edge"] = {100, 100};
  return m;
}

std::string write_map(const std::string& dir, const json& m) {
  const std::string path = dir + "/map.json";
  testing::write_json_file(path, m);
  return path;
}

}  // namespace

TEST_CASE("the map expansion gives MapTR's layers", "[data][nuscenes]") {
  const std::string dir = testing::temp_dir("map_expansion");
  const auto map = LocationMap::load(write_map(dir, small_map("1.3")));
  CHECK(map.version() == "1.3");
  const auto& l = map.layers();
  REQUIRE(l.dividers.size() == 2);  // road dividers, then lane dividers
  CHECK(l.dividers[0].front().x() == 20);
  CHECK(l.dividers[1].front().x() == 0);
  REQUIRE(l.crossings.size() == 1);
  CHECK(l.crossings[0].exterior.size() == 4);  // closed: first point repeated
  REQUIRE(l.road_surfaces.size() == 1);        // road_segment; not drivable_area or road_block
  CHECK(l.road_surfaces[0].holes.size() == 1);
  CHECK(l.road_surfaces[0].holes[0].size() == 5);
  REQUIRE(l.lanes.size() == 1);  // lane, a layer of its own (unioned on its own first, as MapTR)
  CHECK(l.lanes[0].exterior.size() == 4);
  // The query keeps what meets the box.
  const auto near = map.query({{-1, -1}, {5, 5}});
  CHECK(near.dividers.size() == 1);
  CHECK(near.road_surfaces.size() + near.lanes.size() == 1);
  CHECK(near.crossings.empty());
  CHECK(map.query({{50, 50}, {60, 60}}).dividers.empty());
  fs::remove_all(dir);
}

TEST_CASE("invalid polygons and empty holes are left out, as MapTR and the devkit do", "[data][nuscenes]") {
  const std::string dir = testing::temp_dir("map_expansion_invalid");
  auto m = small_map("1.3");
  // A bow-tie lane (self-intersecting: not valid in shapely) and an empty hole of the road segment.
  m["polygon"].push_back(
      {{"token", tok(202)}, {"exterior_node_tokens", {tok(0), tok(2), tok(1), tok(3)}}, {"holes", json::array()}});
  m["lane"].push_back({{"token", tok(307)}, {"polygon_token", tok(202)}});
  m["polygon"][0]["holes"].push_back({{"node_tokens", json::array()}});
  const auto map = LocationMap::load(write_map(dir, m));
  CHECK(map.invalid_polygons() == 1);
  REQUIRE(map.layers().road_surfaces.size() == 1);  // the segment
  REQUIRE(map.layers().lanes.size() == 1);          // and the valid lane
  CHECK(map.layers().road_surfaces[0].holes.size() == 1);
  fs::remove_all(dir);
}

TEST_CASE("the map expansion of the synthetic world reads back with every layer", "[data][nuscenes]") {
  const auto world = testing::nuscenes_world_options();
  const data::synthetic::SyntheticDataset d(world, data::Split::kTrain);
  const auto scene = d.scene(0);
  const std::string dir = testing::temp_dir("map_expansion_synth");
  const auto map = LocationMap::load(write_map(dir, data::synthetic::map_expansion_json(scene.network, "x")));
  CHECK(map.layers().dividers.size() == scene.layers.dividers.size());
  CHECK(map.layers().crossings.size() == scene.layers.crossings.size());
  // road_segment polygons: the road surfaces and one with a hole inside them; lane polygons: one
  // per lane; the bow-tie ped_crossing and road_segment are left out as not valid.
  REQUIRE(map.layers().road_surfaces.size() == scene.layers.road_surfaces.size() + 1);
  CHECK(map.layers().road_surfaces.back().holes.size() == 1);
  CHECK(map.layers().lanes.size() > scene.layers.road_surfaces.size());
  CHECK(map.invalid_polygons() == 2);
  fs::remove_all(dir);
}

TEST_CASE("map expansion errors", "[data][nuscenes]") {
  const std::string dir = testing::temp_dir("map_expansion_errors");
  SECTION("version 1.2 and older") {
    CHECK_THROWS_WITH(
        LocationMap::load(write_map(dir, small_map("1.2"))),
        Catch::Contains("map.json") && Catch::Contains("version 1.2 is not supported") && Catch::Contains("1.3"));
    auto m = small_map("1.3");
    m.erase("version");
    CHECK_THROWS_WITH(LocationMap::load(write_map(dir, m)), Catch::Contains("no \"version\""));
    CHECK(map_version_supported("1.3"));
    CHECK(map_version_supported("1.10"));
    CHECK(map_version_supported("2.0"));
    CHECK_FALSE(map_version_supported("1.2"));
    CHECK_FALSE(map_version_supported("1"));
    CHECK_FALSE(map_version_supported("v1.3"));
    CHECK_FALSE(map_version_supported("1.x"));
  }
  SECTION("a missing file") {
    CHECK_THROWS_WITH(LocationMap::load(dir + "/boston-seaport.json"),
                      Catch::Contains("boston-seaport.json") && Catch::Contains("missing map expansion file"));
  }
  SECTION("bad references") {
    auto m = small_map("1.3");
    m["lane"][0]["polygon_token"] = tok(999);
    CHECK_THROWS_WITH(LocationMap::load(write_map(dir, m)),
                      Catch::Contains("lane") && Catch::Contains("unknown polygon"));
    m = small_map("1.3");
    m["line"][0]["node_tokens"][1] = tok(998);
    CHECK_THROWS_WITH(LocationMap::load(write_map(dir, m)), Catch::Contains("unknown node " + tok(998)));
    m = small_map("1.3");
    m["node"].push_back(m["node"][0]);
    CHECK_THROWS_WITH(LocationMap::load(write_map(dir, m)), Catch::Contains("node: duplicate token"));
  }
  SECTION("truncated") {
    const std::string path = write_map(dir, small_map("1.3"));
    fs::resize_file(path, fs::file_size(path) - 40);
    CHECK_THROWS_WITH(LocationMap::load(path), Catch::Contains("map.json: line ") && Catch::Contains("column"));
  }
  fs::remove_all(dir);
}
