#include <fstream>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/result_file.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/fixtures.h"
#include "support/test_cameras.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using nlohmann::json;

namespace {

json base(const json& frames, const std::string& frame = "view") {
  return {{"meta",
           {{"bev_range", {-30, -30, 30, 30}},
            {"classes", {"divider", "ped_crossing", "boundary"}},
            {"frame", frame},
            {"units", "m"}}},
          {"frames", frames}};
}

json one(const json& element) {
  return base(json::array({{{"sample", "s0"}, {"view", "CAM_FRONT"}, {"elements", json::array({element})}}}));
}

std::string error_of(const json& j, FileKind kind) {
  try {
    parse_result_file(j, kind, "f.json");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::kInput);
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("result files round-trip with their metadata", "[evaluation][result_file]") {
  ResultFile f =
      testing::file({testing::frame("s0", "CAM_FRONT", {testing::element(1, testing::segment(0, 0, 3, 4, 3), 0.25)}),
                     testing::frame("s1", "CAM_BACK", {})},
                    "mem");
  f.frames[0].camera = testing::make_camera("CAM_FRONT", 0.1, {1.5, 0.2, 1.6});
  f.frames[0].ego_pose = geometry::Rigid3::from_yaw(0.4, {10, 20, 0});
  f.frames[0].scene = "scene-1";
  f.frames[0].timestamp = 1234567;
  f.frames[0].image = "img/s0.jpg";
  const std::string path = testing::temp_dir("result_file") + "/pred.json";
  write_result_file(path, f, FileKind::kPredictions);
  const ResultFile g = read_result_file(path, FileKind::kPredictions);
  REQUIRE(g.frames.size() == 2);
  const ResultFrame& a = g.frames[0];
  CHECK(a.sample == "s0");
  CHECK(a.view == "CAM_FRONT");
  REQUIRE(a.elements.size() == 1);
  CHECK(a.elements[0].cls == 1);
  CHECK(a.elements[0].score == 0.25);
  CHECK((a.elements[0].points[2] - Eigen::Vector2d(3, 4)).norm() < 1e-12);
  REQUIRE(a.camera);
  CHECK(a.camera->intrinsics.fx == 400);
  CHECK(a.camera->intrinsics.width == 800);
  CHECK(a.camera->intrinsics.height == 600);
  CHECK((a.camera->cam_to_ego.rotation - f.frames[0].camera->cam_to_ego.rotation).norm() < 1e-9);
  REQUIRE(a.ego_pose);
  CHECK(a.ego_pose->yaw() == Approx(0.4));
  CHECK(a.scene == "scene-1");
  CHECK(*a.timestamp == 1234567);
  CHECK(a.image == "img/s0.jpg");
  CHECK(g.frames[1].elements.empty());
  CHECK_FALSE(g.frames[1].camera.has_value());
}

TEST_CASE("malformed and inconsistent files are input errors naming the place", "[evaluation][result_file]") {
  const std::string dir = testing::temp_dir("result_file_bad");
  std::ofstream(dir + "/bad.json") << "{\"meta\": [1, 2";
  CHECK_THROWS_WITH(read_result_file(dir + "/bad.json", FileKind::kGroundTruth), Catch::Contains("malformed JSON"));
  CHECK_THROWS_WITH(read_result_file(dir + "/nope.json", FileKind::kGroundTruth), Catch::Contains("cannot open"));
  const json pts = json::array({{0, 0}, {1, 1}});
  CHECK_THAT(error_of(one({{"class", 5}, {"score", 0.5}, {"points", pts}}), FileKind::kPredictions),
             Catch::Contains("frames[0] (s0/CAM_FRONT): elements[0].class") && Catch::Contains("outside [0, 3)"));
  CHECK_THAT(error_of(one({{"class", 0}, {"points", pts}}), FileKind::kPredictions),
             Catch::Contains("missing \"score\""));
  CHECK_THAT(error_of(one({{"class", 0}, {"score", 0.5}, {"points", pts}}), FileKind::kGroundTruth),
             Catch::Contains("must not carry \"score\""));
  CHECK_THAT(error_of(one({{"class", 0}, {"points", json::array({{0, 0}})}}), FileKind::kGroundTruth),
             Catch::Contains("at least 2"));
  CHECK_THAT(error_of(one({{"class", 0}, {"points", json::array({{0, 0}, {1, "x"}})}}), FileKind::kGroundTruth),
             Catch::Contains("points[1][1]: expected a number"));
  CHECK_THAT(error_of(one({{"class", 0.5}, {"points", pts}}), FileKind::kGroundTruth),
             Catch::Contains("integer class id"));
  const json frame = {{"sample", "s0"}, {"view", "F"}, {"elements", json::array()}};
  CHECK_THAT(error_of(base(json::array({frame, frame})), FileKind::kGroundTruth),
             Catch::Contains("frames[1] (s0/F): duplicate frame"));
  CHECK_THAT(error_of(base(json::array({{{"sample", "s0"}, {"view", "F"}}})), FileKind::kGroundTruth),
             Catch::Contains("missing \"elements\""));
  CHECK_THAT(error_of(base(json::array({frame}), "ego"), FileKind::kPredictions), Catch::Contains("no \"view\""));
  CHECK_THAT(error_of(base(json::array({frame}), "ego"), FileKind::kGroundTruth), Catch::Contains("view frame"));
  json j = base(json::array());
  j["meta"]["units"] = "px";
  CHECK_THAT(error_of(j, FileKind::kGroundTruth), Catch::Contains("meta.units: must be \"m\""));
  j = base(json::array());
  j["meta"].erase("bev_range");
  CHECK_THAT(error_of(j, FileKind::kGroundTruth), Catch::Contains("meta: missing \"bev_range\""));
  json cam = frame;
  cam["camera"] = {{"intrinsics", {{400, 0, 400}, {0, 400, 300}, {0, 0, 1}}}, {"image_size", {600, 800}}};
  CHECK_THAT(error_of(base(json::array({cam})), FileKind::kGroundTruth),
             Catch::Contains("camera: missing \"sensor2ego\""));
  // An empty frame list and empty frames are valid.
  CHECK(parse_result_file(base(json::array({frame})), FileKind::kGroundTruth, "f").frames[0].elements.empty());
}
