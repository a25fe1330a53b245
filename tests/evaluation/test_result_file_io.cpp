// The streaming result-file reader and writer (docs/evaluation.md, "Result files at scale"):
// round trips bit for bit on any thread count and block size, files of the previous writer, key
// order, and problems reported in file order while chunks are parsed in parallel.
#include <cmath>
#include <fstream>
#include <sstream>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/evaluation/result_file.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using nlohmann::json;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// What the previous writer produced: nlohmann objects (keys sorted), dump() per frame.
std::string previous_writer_text(const ResultFile& file, FileKind kind) {
  auto pose = [](const geometry::Rigid3& p) {
    const Eigen::Vector4d q = p.quaternion_wxyz();
    return json{{"rotation", {q[0], q[1], q[2], q[3]}},
                {"translation", {p.translation.x(), p.translation.y(), p.translation.z()}}};
  };
  const json meta = {{"bev_range", file.meta.bev_range},
                     {"classes", file.meta.classes},
                     {"frame", file.meta.frame == CoordinateFrame::kView ? "view" : "ego"},
                     {"units", file.meta.units}};
  std::string text = "{\"meta\": " + meta.dump() + ",\n \"frames\": [";
  for (size_t i = 0; i < file.frames.size(); ++i) {
    const ResultFrame& f = file.frames[i];
    json jf = {{"sample", f.sample}};
    if (file.meta.frame == CoordinateFrame::kView) jf["view"] = f.view;
    json els = json::array();
    for (const ResultElement& e : f.elements) {
      json pts = json::array();
      for (const auto& p : e.points) pts.push_back({p.x(), p.y()});
      json je = {{"class", e.cls}, {"points", pts}};
      if (kind == FileKind::kPredictions) je["score"] = e.score;
      els.push_back(je);
    }
    jf["elements"] = els;
    if (f.camera) {
      const auto& k = f.camera->intrinsics;
      jf["camera"] = {{"intrinsics", {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}}},
                      {"image_size", {k.height, k.width}},
                      {"sensor2ego", pose(f.camera->cam_to_ego)}};
    }
    if (f.ego_pose) jf["ego_pose"] = pose(*f.ego_pose);
    if (!f.scene.empty()) jf["scene"] = f.scene;
    if (f.timestamp) jf["timestamp"] = *f.timestamp;
    if (!f.image.empty()) jf["image"] = f.image;
    text += (i ? ",\n  " : "\n  ") + jf.dump();
  }
  return text + "\n]}\n";
}

std::string error_of(const std::string& text, FileKind kind, int threads = 2, size_t block = 512) {
  try {
    ReadSettings o;
    o.num_threads = threads;
    o.block_bytes = block;
    parse_result_text(text, kind, "f.json", o);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::kInput);
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("result files round-trip bit for bit on any thread count and block size", "[evaluation][result_file]") {
  const std::string dir = testing::temp_dir("result_file_io");
  for (const FileKind kind : {FileKind::kPredictions, FileKind::kGroundTruth}) {
    const ResultFile f = testing::random_file(kind == FileKind::kPredictions ? 1 : 2, 240, 12, 40, kind);
    const std::string path = dir + (kind == FileKind::kPredictions ? "/pred.json" : "/gt.json");
    write_result_file(path, f, kind, 2);
    const std::string text = slurp(path);
    CHECK(text == format_result_file(f, kind));  // parallel and serial formatting agree
    for (const int threads : {1, 2, 3}) {
      for (const size_t block : {size_t{200}, size_t{4096}, size_t{8} << 20}) {
        ReadSettings o;
        o.num_threads = threads;
        o.block_bytes = block;
        std::string why;
        CHECK(testing::same_content(f, read_result_file(path, kind, o), &why));
        INFO(why << " threads " << threads << " block " << block);
        CHECK(why.empty());
      }
    }
    // Valid JSON in the schema: nlohmann reads the same numbers.
    const json j = json::parse(text);
    REQUIRE(j["frames"].size() == 240);
    const auto& e = f.frames[1].elements.at(0);
    CHECK(testing::same_bits(j["frames"][1]["elements"][0]["points"][1][0].get<double>(), e.points[1].x()));
    CHECK(j["frames"][1]["view"] == "CAM_BACK");
    CHECK(j["frames"][1].contains("score") == false);
    CHECK(j["frames"][0]["camera"]["image_size"][0].get<double>() == 900);
  }
}

TEST_CASE("metrics of files read back equal those of the frames in memory", "[evaluation][result_file]") {
  const ResultFile gt = testing::random_file(31, 150, 10, 30, FileKind::kGroundTruth);
  ResultFile pred = gt;
  std::mt19937 rng(4);
  for (auto& f : pred.frames) {
    for (auto& e : f.elements) {
      e.score = std::uniform_real_distribution<double>(0, 1)(rng);
      for (auto& p : e.points) p += Eigen::Vector2d(0.01 * (rng() % 100), -0.01 * (rng() % 100));
    }
  }
  const std::string dir = testing::temp_dir("result_file_metrics");
  write_result_file(dir + "/gt.json", gt, FileKind::kGroundTruth);
  write_result_file(dir + "/pred.json", pred, FileKind::kPredictions);
  EvalOptions o;
  o.miou("off");
  const std::vector<NamedConfig> configs = {{"three", {"CAM_FRONT", "CAM_BACK", "CAM_FRONT_LEFT"}}};
  const EvalResult a = evaluate(gt, pred, configs, o, {-30, -30, 30, 30});
  const EvalResult b =
      evaluate(read_result_file(dir + "/gt.json", FileKind::kGroundTruth),
               read_result_file(dir + "/pred.json", FileKind::kPredictions), configs, o, {-30, -30, 30, 30});
  REQUIRE(a.configs[0].map.has_value());
  CHECK(*a.configs[0].map > 0.05);  // a real score, not a degenerate 0 or 1
  CHECK(*a.configs[0].map < 0.95);
  CHECK(testing::same_bits(*a.configs[0].map, b.configs[0].map.value_or(-1)));
  REQUIRE(a.configs[0].per_view.size() == 3);
  for (const auto& [view, m] : a.configs[0].per_view) {
    CHECK(testing::same_bits(mean_ap(m).value_or(-1), mean_ap(b.configs[0].per_view.at(view)).value_or(-2)));
  }
}

TEST_CASE("files of the previous writer (sorted keys) read the same", "[evaluation][result_file]") {
  for (const FileKind kind : {FileKind::kPredictions, FileKind::kGroundTruth}) {
    const ResultFile f = testing::random_file(5, 60, 8, 30, kind);
    std::string why;
    CHECK(testing::same_content(f, parse_result_text(previous_writer_text(f, kind), kind, "old.json"), &why));
    CHECK(why.empty());
  }
}

TEST_CASE("key order, unknown keys and whitespace are free", "[evaluation][result_file]") {
  const std::string text = R"(
  {  "frames" : [ { "elements" : [ { "points" : [ [ 1 , 2 ] , [3,4.5e0] ] , "extra": {"a": [null, true]},
                                     "score" : 0.25 , "class" : 2 } ] ,
                    "view" : "CAM_FRONT" , "sample" : "s\u0030" , "timestamp": 17 } ] ,
     "comment": "unknown keys are skipped",
     "meta" : { "units" : "m" , "frame" : "view" , "classes" : ["a", "b", "c"] , "bev_range" : [-1, -2, 3, 4] } }
  )";
  const ResultFile f = parse_result_text(text, FileKind::kPredictions, "free.json");
  REQUIRE(f.frames.size() == 1);
  CHECK(f.frames[0].sample == "s0");
  CHECK(*f.frames[0].timestamp == 17);
  REQUIRE(f.frames[0].elements.size() == 1);
  CHECK(f.frames[0].elements[0].cls == 2);
  CHECK(f.frames[0].elements[0].score == 0.25);
  CHECK(f.frames[0].elements[0].points[1] == Eigen::Vector2d(3, 4.5));
  CHECK(f.meta.bev_range == std::vector<double>{-1, -2, 3, 4});
}

TEST_CASE("malformed text names line and column, problems come in file order", "[evaluation][result_file]") {
  const std::string good =
      format_result_file(testing::random_file(9, 300, 6, 12, FileKind::kPredictions), FileKind::kPredictions);
  CHECK(error_of(good, FileKind::kPredictions) == "no error");
  // Truncated in the middle of frame 200 (line 203: the meta and "frames" lines come first).
  const size_t cut = good.find("\"sample_66\", \"view\": \"CAM_FRONT_LEFT\"");
  REQUIRE(cut != std::string::npos);
  CHECK_THAT(error_of(good.substr(0, cut + 5), FileKind::kPredictions),
             Catch::StartsWith("f.json: malformed JSON at line 203, column ") && Catch::Contains("end of input"));
  // Two problems: the earlier one in the file is reported, whatever thread parsed it.
  std::string two = good;
  // Replaces the first `from` at or after frame `frame`; returns the frame it landed in.
  auto replace_from_frame = [](std::string& two, int frame, const std::string& from, const std::string& to) {
    size_t at = 0;
    for (int i = 0; i <= frame; ++i) at = two.find("{\"sample\": ", at + 1);
    at = two.find(from, at);
    REQUIRE(at != std::string::npos);
    two.replace(at, from.size(), to);
    int landed = -1;
    for (size_t p = two.find("{\"sample\": "); p < at; p = two.find("{\"sample\": ", p + 1)) ++landed;
    return landed;
  };
  replace_from_frame(two, 250, "\"class\": ", "\"class\": 1");
  const int bad = replace_from_frame(two, 100, "\"points\": [[", "\"points\": [[\"x\", 0], [");
  REQUIRE(bad >= 100);
  REQUIRE(bad < 250);
  for (const int threads : {1, 2, 4}) {
    CHECK_THAT(error_of(two, FileKind::kPredictions, threads), Catch::Contains("frames[" + std::to_string(bad) + "]") &&
                                                                   Catch::Contains("expected a number, got string"));
  }
  // Problems in neighbouring frames, parsed at the same time by different threads.
  std::string near = good;
  const int first_bad = replace_from_frame(near, 150, "\"score\": ", "\"score\": \"s\", \"x\": ");
  replace_from_frame(near, first_bad + 1, "\"class\": ", "\"class\": 1");
  replace_from_frame(near, first_bad + 2, "\"points\": [[", "\"points\": [[{}, 0], [");
  for (const int threads : {2, 4, 8}) {
    CHECK_THAT(
        error_of(near, FileKind::kPredictions, threads, 256),
        Catch::Contains("frames[" + std::to_string(first_bad) + "]") && Catch::Contains("score: expected a number"));
  }
  // A schema problem before a syntax problem of the list itself (a missing comma, too deep a
  // nesting) is reported first, whatever the block size (the frames cut before the syntax
  // problem are parsed before it is reported).
  for (const std::string& later : {std::string("}{"), std::string(200, '[')}) {
    std::string mixed = good;
    const int bad_class = replace_from_frame(mixed, 3, "\"class\": ", "\"class\": 9");
    size_t at = 0;
    for (int i = 0; i <= bad_class + 3; ++i) at = mixed.find("{\"sample\": ", at + 1);
    mixed.replace(at - 5, 3, later == "}{" ? "}  " : later);  // ",\n  " before that frame
    for (const int threads : {1, 2}) {
      for (const size_t block : {size_t{256}, size_t{8} << 20}) {
        CHECK_THAT(error_of(mixed, FileKind::kPredictions, threads, block),
                   Catch::Contains("frames[" + std::to_string(bad_class) + "]") && Catch::Contains("class id 9"));
      }
    }
  }
  CHECK_THAT(error_of(good.substr(0, good.size() - 1) + std::string(3, '\0'), FileKind::kPredictions),
             Catch::Contains("unexpected text after the document"));
  std::string empty_slot = good;
  empty_slot.insert(empty_slot.find(",\n  {\"sample\": ") + 1, ",");
  CHECK_THAT(error_of(empty_slot, FileKind::kPredictions),
             Catch::Contains("malformed JSON") && Catch::Contains("expected a value"));
  // A duplicate frame is reported at the second occurrence, before a later problem.
  std::string dup = good;
  const size_t s5 = dup.find("\"sample\": \"sample_5\"");
  dup.replace(dup.find("\"sample\": \"sample_40\""), 21, dup.substr(s5, 20));
  CHECK_THAT(error_of(dup, FileKind::kPredictions),
             Catch::Contains("frames[120] (sample_5/CAM_FRONT): duplicate frame"));
  CHECK_THAT(error_of(dup + "x", FileKind::kPredictions), Catch::Contains("duplicate frame"));
  CHECK_THAT(error_of(good + "x", FileKind::kPredictions), Catch::Contains("unexpected text after the document"));
  CHECK_THAT(error_of("[1, 2]", FileKind::kPredictions), Catch::Contains("expected a JSON object with \"meta\""));
  CHECK_THAT(error_of("", FileKind::kPredictions), Catch::Contains("malformed JSON at line 1, column 1"));
  CHECK_THAT(error_of("{\"meta\": {}, \"meta\": {}}", FileKind::kPredictions), Catch::Contains("meta: missing"));
  const std::string meta =
      R"({"meta": {"bev_range": [-30, -30, 30, 30], "classes": ["a"], "frame": "view", "units": "m"}, "frames": )";
  CHECK_THAT(error_of(meta + "{}}", FileKind::kPredictions), Catch::Contains("f.json: frames: expected a list"));
  CHECK_THAT(error_of(meta + "[{\"sample\": \"s\", \"sample\": \"t\"}]}", FileKind::kPredictions),
             Catch::Contains("frames[0]: duplicate key \"sample\""));
  CHECK_THAT(
      error_of(meta + "[{\"sample\": \"s\", \"view\": \"v\", \"elements\": [{\"class\": 99999999999999999999999, "
                      "\"score\": 1e999, \"points\": [[0, 0], [1, 1]]}]}]}",
               FileKind::kPredictions),
      Catch::Contains("class id 99999999999999999999999 is outside [0, 1)"));
  CHECK_THAT(error_of(meta + "[{\"sample\": \"s\", \"view\": \"v\", \"elements\": [{\"class\": 0, "
                             "\"score\": 1e999, \"points\": [[0, 0], [1, 1]]}]}]}",
                      FileKind::kPredictions),
             Catch::Contains("elements[0].score: value is not finite"));
  CHECK_THAT(error_of(meta + "[{\"sample\": \"s\", \"view\": \"v\", \"elements\": [{\"class\": 0, "
                             "\"score\": 1, \"points\": [[0, 0], [1, -1e400]]}]}]}",
                      FileKind::kPredictions),
             Catch::Contains("points[1][1]: value is not finite"));
}

TEST_CASE("a frame longer than ReadSettings::max_frame_bytes is refused at its line", "[evaluation][result_file]") {
  ResultFile file = testing::random_file(5, 40, 6, 12, FileKind::kPredictions);
  // Frame 20 gets 400 extra points (about 16 KB of text); the others are 1 to 3 KB.
  auto& elements = file.frames[20].elements;
  if (elements.empty()) elements.emplace_back().score = 0.5;
  for (int k = 0; k < 400; ++k) elements[0].points.emplace_back(0.123456789 * k + 1e-3, -0.987654321 * k - 1e-3);
  const std::string text = format_result_file(file, FileKind::kPredictions);
  ReadSettings o;
  o.block_bytes = 1024;
  CHECK_NOTHROW(parse_result_text(text, FileKind::kPredictions, "f.json", o));
  o.max_frame_bytes = 8192;
  try {
    parse_result_text(text, FileKind::kPredictions, "f.json", o);
    FAIL("no error");
  } catch (const Error& e) {
    // Line 23: the meta and "frames" lines, then frames 0..19.
    CHECK_THAT(e.what(), Catch::StartsWith("f.json: malformed JSON at line 23, column 3: a single value longer "
                                           "than 8192 bytes"));
  }
}

TEST_CASE("non-finite numbers and invalid UTF-8 are not written", "[evaluation][result_file]") {
  ResultFile f = testing::random_file(3, 4, 3, 5, FileKind::kPredictions);
  f.frames[2].elements.push_back(testing::element(0, {{0, 0}, {std::nan(""), 1}}, 0.5));
  const std::string dir = testing::temp_dir("result_file_nan");
  CHECK_THROWS_WITH(write_result_file(dir + "/p.json", f, FileKind::kPredictions),
                    Catch::Contains("frames[2] (sample_0/CAM_FRONT_LEFT): elements[") && Catch::Contains("non-finite"));
  CHECK_FALSE(std::ifstream(dir + "/p.json").good());  // nothing half-written left behind
  f.frames[2].elements.pop_back();
  f.frames[1].scene = "bad \xff";
  CHECK_THROWS_WITH(format_result_file(f, FileKind::kPredictions), Catch::Contains("not valid UTF-8"));
}
