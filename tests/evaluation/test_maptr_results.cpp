#include <fstream>
#include <string>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/maptr_results.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap::evaluation;

namespace {

const std::vector<std::string> kClasses = {"divider", "ped_crossing", "boundary"};

// A result file as MapTR's _format_bbox writes it through mmcv.dump (modality meta, numpy values
// as lists and plain numbers).
const char* kTwoSamples = R"({"meta": {"use_lidar": false, "use_camera": true, "use_radar": false, "use_map": false,
 "use_external": true},
 "results": [
  {"sample_token": "aaa", "vectors": [
    {"pts": [[1.0, 2.0], [3.0, 4.5]], "pts_num": 2, "cls_name": "divider", "type": 0, "confidence_level": 0.75},
    {"pts": [[-2.0, 10.0], [2.0, 10.0], [2.0, 14.0], [-2.0, 10.0]], "pts_num": 4, "cls_name": "ped_crossing",
     "type": 1, "confidence_level": 0.5}]},
  {"sample_token": "bbb", "vectors": []}]})";

std::string write(const std::string& name, const std::string& text) {
  const std::string path = flexmap::testing::temp_dir("maptr_results") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("MapTR's result file reads as ego-frame predictions, LiDAR axes turned", "[evaluation][maptr]") {
  const ResultFile f = parse_maptr_results(kTwoSamples, kClasses, "nuscmap_results.json");
  CHECK(f.meta.frame == CoordinateFrame::kEgo);
  CHECK(f.meta.classes == kClasses);
  REQUIRE(f.frames.size() == 2);
  CHECK(f.frames[0].sample == "aaa");
  CHECK(f.frames[0].view.empty());
  REQUIRE(f.frames[0].elements.size() == 2);
  const ResultElement& d = f.frames[0].elements[0];
  CHECK(d.cls == 0);
  CHECK(d.score == 0.75);
  // MapTR's (x right, y forward) -> this project's (x forward, y left): (x, y) -> (y, -x).
  REQUIRE(d.points.size() == 2);
  CHECK(d.points[0] == Eigen::Vector2d(2.0, -1.0));
  CHECK(d.points[1] == Eigen::Vector2d(4.5, -3.0));
  const ResultElement& c = f.frames[0].elements[1];
  CHECK(c.cls == 1);
  CHECK(c.points.front() == c.points.back());         // a closed ring stays closed
  CHECK(c.points[1] == Eigen::Vector2d(10.0, -2.0));  // 10 m ahead, 2 m to the right
  CHECK(f.frames[1].sample == "bbb");
  CHECK(f.frames[1].elements.empty());
}

TEST_CASE("bad MapTR result files are input errors naming the place", "[evaluation][maptr]") {
  auto fails_with = [](const std::string& text, const std::string& what) {
    INFO(text);
    CHECK_THROWS_WITH(parse_maptr_results(text, kClasses, "r.json"),
                      Catch::Contains("r.json") && Catch::Contains(what));
  };
  const std::string vec = R"({"pts": [[0, 0], [1, 1]], "pts_num": 2, "cls_name": "divider", "confidence_level": 0.5})";
  auto one = [](const std::string& v) { return R"({"results": [{"sample_token": "t", "vectors": [)" + v + "]}]}"; };
  fails_with(one(vec).replace(one(vec).find("\"pts_num\": 2"), 12, "\"pts_num\": 3"),
             "results[0] (t): vectors[0].pts_num: 3 but \"pts\" has 2 points");
  fails_with(one(R"({"pts": [[0, 0], [1, 1]], "pts_num": 2, "cls_name": "lane", "confidence_level": 0.5})"),
             "unknown class \"lane\"");
  fails_with(one(R"({"pts": [[0, 0], [1, 1]], "pts_num": 2, "cls_name": "divider"})"), "missing \"confidence_level\"");
  fails_with(one(R"({"pts": [[0, 0]], "pts_num": 1, "cls_name": "divider", "confidence_level": 0.5})"),
             "needs at least 2 points");
  fails_with(one(R"({"pts": [[0, 0], [1]], "pts_num": 2, "cls_name": "divider", "confidence_level": 0.5})"),
             "vectors[0].pts[1]: expected a point [x, y]");
  fails_with(R"({"results": [{"vectors": []}]})", "results[0]: missing \"sample_token\"");
  fails_with(R"({"results": [{"sample_token": "t", "vectors": []}, {"sample_token": "t", "vectors": []}]})",
             "results[1]: sample_token t given twice");
  fails_with(R"({"results": [{"sample_token": "t", "vectors": [], "vectors": []}]})", "duplicate key \"vectors\"");
  fails_with(R"({"meta": {}})", "missing \"results\"");
  fails_with("{\"results\": [\n {\"sample_token\": \"t\",, }]}", "malformed JSON at line 2");
}

TEST_CASE("prediction files are told apart by their top-level keys", "[evaluation][maptr]") {
  CHECK(prediction_format(write("maptr.json", kTwoSamples)) == PredictionFormat::kMapTR);
  CHECK(prediction_format(write("flexmap.json", R"({"meta": {"frame": "ego"}, "frames": []})")) ==
        PredictionFormat::kFlexMap);
  CHECK_THROWS_WITH(prediction_format(write("neither.json", R"({"meta": {}, "vectors": []})")),
                    Catch::Contains("neither.json") && Catch::Contains("neither \"frames\" nor \"results\""));
  CHECK_THROWS_WITH(prediction_format(write("both.json", R"({"frames": [], "results": []})")),
                    Catch::Contains("both \"frames\" and \"results\""));
  CHECK_THROWS_WITH(prediction_format(write("list.json", "[1, 2]")), Catch::Contains("neither"));
  CHECK_THROWS_WITH(prediction_format(write("broken.json", "{\"results\": [")), Catch::Contains("malformed JSON"));
}
