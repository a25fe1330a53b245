// evaluate_file (predictions streamed through the matching), stream_result_file and
// read_result_meta against the in-memory evaluation and reader.
#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <unordered_set>

#include <Eigen/Geometry>

#include "flexmap/evaluation/evaluator.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::evaluation;

namespace {

const std::vector<double> kRange = {-30, -30, 30, 30};
const std::vector<NamedConfig> kConfigs = {{"front", {"CAM_FRONT"}},
                                           {"three", {"CAM_FRONT", "CAM_BACK", "CAM_FRONT_LEFT"}}};

// Ground truth with a camera, an ego pose (5 m apart) and a scene (4 samples each) on every frame
// (so both mIoUs are computed) and predictions near it: each
// GT element jittered by about 0.5 m with a random score, plus random false positives.
std::pair<ResultFile, ResultFile> near_pair(uint32_t seed, int frames) {
  ResultFile gt = testing::random_file(seed, frames, 8, 30, FileKind::kGroundTruth);
  const ResultFile noise = testing::random_file(seed + 1, frames, 6, 30, FileKind::kPredictions);
  for (auto& f : gt.frames) {
    // A level camera looking along +x of the ego frame, turned by the view's yaw.
    const double yaw = f.view == "CAM_FRONT" ? 0.0 : (f.view == "CAM_BACK" ? M_PI : M_PI / 3);
    Eigen::Matrix3d forward;
    forward << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    geometry::CameraModel camera;
    camera.name = f.view;
    camera.intrinsics = {800, 800, 800, 450, 1600, 900};
    camera.cam_to_ego = geometry::Rigid3::from_matrix(
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * forward, {1.5, 0, 1.6});
    f.camera = camera;
    const int n = std::stoi(f.sample.substr(f.sample.find_last_of('_') + 1));
    f.ego_pose = geometry::Rigid3::from_yaw(0.1 * n, Eigen::Vector3d(5.0 * n, 0.0, 0.0));
    f.scene = "scene_" + std::to_string(n / 4);
  }
  ResultFile pred;
  pred.source = "pred";
  std::mt19937 rng(seed + 2);
  std::normal_distribution<double> jitter(0, 0.5);
  std::uniform_real_distribution<double> score(0, 1);
  for (size_t i = 0; i < gt.frames.size(); ++i) {
    ResultFrame p = testing::frame(gt.frames[i].sample, gt.frames[i].view, noise.frames[i].elements);
    for (const ResultElement& e : gt.frames[i].elements) {
      p.elements.push_back(testing::element(e.cls, testing::shifted(e.points, jitter(rng), jitter(rng)), score(rng)));
    }
    pred.frames.push_back(std::move(p));
  }
  return {gt, pred};
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Every AP, recall, count and the mIoU pixel counts equal (exactly: the same arithmetic).
void check_same_metrics(const EvalResult& a, const EvalResult& b) {
  REQUIRE(a.configs.size() == b.configs.size());
  CHECK(a.warnings == b.warnings);
  for (size_t c = 0; c < a.configs.size(); ++c) {
    const ConfigMetrics& x = a.configs[c];
    const ConfigMetrics& y = b.configs[c];
    CHECK(x.map == y.map);
    CHECK(x.miou_note == y.miou_note);
    CHECK(x.scene_miou_note == y.scene_miou_note);
    REQUIRE(x.scene_miou.has_value() == y.scene_miou.has_value());
    if (x.scene_miou) {
      CHECK(x.scene_miou->intersection == y.scene_miou->intersection);
      CHECK(x.scene_miou->union_px == y.scene_miou->union_px);
    }
    REQUIRE(x.miou.has_value() == y.miou.has_value());
    if (x.miou) {
      CHECK(x.miou->intersection == y.miou->intersection);
      CHECK(x.miou->union_px == y.miou->union_px);
    }
    for (const auto& [view, m] : x.per_view) {
      const StreamMetrics& n = y.per_view.at(view);
      for (size_t k = 0; k < m.size(); ++k) {
        CHECK(m[k].num_gt == n[k].num_gt);
        CHECK(m[k].num_dets == n[k].num_dets);
        CHECK(m[k].ap == n[k].ap);
        CHECK(m[k].recall == n[k].recall);
      }
    }
  }
}

EvalOptions options(const std::string& miou, int64_t threads) {
  EvalOptions o;
  o.miou(miou);
  o.num_threads(threads);
  return o;
}

}  // namespace

TEST_CASE("predictions streamed from a file give the metrics of the in-memory evaluation", "[evaluation][streamed]") {
  const auto [gt, pred] = near_pair(11, 180);
  const std::string dir = testing::temp_dir("streamed_evaluation");
  write_result_file(dir + "/pred.json", pred, FileKind::kPredictions);
  for (const std::string miou : {"on", "off"}) {
    const EvalResult expected = evaluate(gt, pred, kConfigs, options(miou, 1), kRange);
    REQUIRE(expected.configs[1].map.has_value());
    CHECK(*expected.configs[1].map > 0.2);  // a real score, not a degenerate 0 or 1
    CHECK(*expected.configs[1].map < 0.95);
    CHECK(expected.configs[1].miou.has_value() == (miou == "on"));
    CHECK(expected.configs[1].scene_miou.has_value() == (miou == "on"));
    if (miou == "on") CHECK(*expected.configs[1].scene_miou->mean > 0.05);
    if (miou == "on") {
      // The per-sample accumulation gives the pixel counts of sample_miou over all samples at once.
      for (size_t c = 0; c < kConfigs.size(); ++c) {
        const auto samples = config_samples(gt, kConfigs[c]);
        std::vector<std::vector<const ResultFrame*>> preds;
        for (const auto& views : samples) {
          preds.emplace_back();
          for (const ResultFrame* g : views)
            preds.back().push_back(&pred.frames[static_cast<size_t>(g - gt.frames.data())]);
        }
        const MiouResult direct = sample_miou(samples, preds, miou_settings(options(miou, 1)), 1);
        CHECK(direct.intersection == expected.configs[c].miou->intersection);
        CHECK(direct.union_px == expected.configs[c].miou->union_px);
        CHECK(*direct.mean > 0.05);
      }
    }
    for (const int threads : {1, 2, 3}) {
      for (const size_t block : {size_t{512}, size_t{8} << 20}) {
        INFO("mIoU " << miou << ", threads " << threads << ", block " << block);
        ReadSettings ro;
        ro.num_threads = threads;
        ro.block_bytes = block;
        check_same_metrics(expected,
                           evaluate_file(gt, dir + "/pred.json", kConfigs, options(miou, threads), kRange, ro));
      }
    }
  }
}

TEST_CASE("the kept predictions are the elements at or above the score threshold, in GT order",
          "[evaluation][streamed]") {
  const auto [gt, pred] = near_pair(12, 60);
  const std::string dir = testing::temp_dir("streamed_kept");
  write_result_file(dir + "/pred.json", pred, FileKind::kPredictions);
  const EvalOptions o = options("off", 2);
  ResultFile kept;
  evaluate_file(gt, dir + "/pred.json", {kConfigs[0]}, o, kRange, {}, &kept);
  ResultFile expected;
  size_t dropped = 0;
  for (const ResultFrame& f : pred.frames) {
    if (f.view != "CAM_FRONT") continue;  // only the evaluated stream
    ResultFrame k = testing::frame(f.sample, f.view, {});
    for (const ResultElement& e : f.elements) {
      if (e.score >= o.score_threshold())
        k.elements.push_back(e);
      else
        ++dropped;
    }
    expected.frames.push_back(std::move(k));
  }
  CHECK(dropped > 50);
  std::string why;
  CHECK(testing::same_content(expected, kept, &why));
  INFO(why);
  CHECK(kept.source == dir + "/pred.json");
  // Only the frames asked for (while mIoU on both configurations drops its copies as it goes).
  const std::unordered_set<std::string> some = {"sample_3/CAM_FRONT", "sample_7/CAM_FRONT"};
  ResultFile two;
  const EvalResult r = evaluate_file(gt, dir + "/pred.json", kConfigs, options("on", 2), kRange, {}, &two, &some);
  REQUIRE(two.frames.size() == 2);
  CHECK(two.frames[0].sample == "sample_3");
  CHECK(two.frames[1].sample == "sample_7");
  CHECK(two.frames[1].elements.size() == expected.frames[7].elements.size());
  check_same_metrics(evaluate(gt, pred, kConfigs, options("on", 1), kRange), r);
}

TEST_CASE("streamed evaluation errors name the file and the frame", "[evaluation][streamed]") {
  const auto [gt, pred] = near_pair(13, 30);
  const std::string dir = testing::temp_dir("streamed_errors");
  const std::string path = dir + "/pred.json";
  const EvalOptions o = options("auto", 2);
  auto run = [&](const ResultFile& p) {
    write_result_file(path, p, FileKind::kPredictions);
    ReadSettings ro;
    ro.block_bytes = 512;
    return evaluate_file(gt, path, kConfigs, o, kRange, ro);
  };
  ResultFile orphan = pred;
  orphan.frames.push_back(testing::frame("sample_99", "CAM_BACK", {}));
  orphan.frames.push_back(testing::frame("sample_98", "CAM_BACK", {}));
  CHECK_THROWS_WITH(run(orphan), Catch::Contains(path) &&
                                     Catch::Contains("2 prediction frame(s) have no ground-truth") &&
                                     Catch::Contains("first: sample_99/CAM_BACK"));
  ResultFile missing = pred;
  missing.frames.erase(missing.frames.begin() + 4);
  CHECK_THROWS_WITH(run(missing), Catch::Contains("1 ground-truth frame(s) of the evaluated streams have no "
                                                  "prediction frame (first: sample_1/CAM_BACK)"));
  ResultFile twice = pred;
  twice.frames.push_back(pred.frames[7]);
  CHECK_THROWS_WITH(run(twice),
                    Catch::Contains(path + ": frames[30] (sample_2/CAM_BACK)") && Catch::Contains("duplicate frame"));
  ResultFile classes = pred;
  classes.meta.classes = {"divider", "ped_crossing"};
  CHECK_THROWS_WITH(run(classes), Catch::Contains(path + ": meta.classes"));
  ResultFile ego = pred;
  ego.meta.frame = CoordinateFrame::kEgo;
  for (auto& f : ego.frames) f.view.clear();
  ego.frames.resize(1);
  CHECK_THROWS_WITH(run(ego), Catch::Contains("ego-frame predictions must be moved to the view frames first"));
  // A syntax error after many frames: reported by line and column, not a partial evaluation.
  std::string text = format_result_file(pred, FileKind::kPredictions);
  text.insert(text.rfind("\"sample\""), "]");
  write_text(path, text);
  CHECK_THROWS_WITH(evaluate_file(gt, path, kConfigs, o, kRange), Catch::Contains("malformed JSON at line"));
  // In memory, a frame given twice is an error too (it used to be matched once, silently).
  CHECK_THROWS_WITH(evaluate(gt, twice, kConfigs, o, kRange),
                    Catch::Contains("pred: frames[30] (sample_2/CAM_BACK): duplicate frame"));
}

TEST_CASE("stream_result_file hands every frame once with its index", "[evaluation][streamed]") {
  const ResultFile f = testing::random_file(14, 300, 6, 20, FileKind::kPredictions);
  const std::string dir = testing::temp_dir("stream_result_file");
  write_result_file(dir + "/pred.json", f, FileKind::kPredictions);
  struct Counter final : FrameConsumer {
    std::mutex mutex;
    std::vector<std::string> keys = std::vector<std::string>(300);
    std::atomic<int> frames{0};
    int begun = 0;
    void begin(const ResultMeta& meta, const std::string&) override {
      CHECK(frames == 0);
      CHECK(meta.frame == CoordinateFrame::kView);
      ++begun;
    }
    void frame(const ResultFrame& fr, size_t index) override {
      std::lock_guard<std::mutex> lock(mutex);
      keys.at(index) = frame_key(fr.sample, fr.view) + ":" + std::to_string(fr.elements.size());
      ++frames;
    }
  };
  for (const int threads : {1, 2}) {
    Counter c;
    ReadSettings ro;
    ro.num_threads = threads;
    ro.block_bytes = 1000;
    stream_result_file(dir + "/pred.json", FileKind::kPredictions, c, ro);
    CHECK(c.begun == 1);
    CHECK(c.frames == 300);
    for (size_t i = 0; i < f.frames.size(); ++i) {
      CHECK(c.keys[i] ==
            frame_key(f.frames[i].sample, f.frames[i].view) + ":" + std::to_string(f.frames[i].elements.size()));
    }
  }
}

TEST_CASE("read_result_meta reads the meta object without the frames", "[evaluation][streamed]") {
  const std::string dir = testing::temp_dir("read_result_meta");
  write_text(dir + "/a.json",
             R"({"meta": {"bev_range": [-15, -30, 15, 30], "classes": ["divider"], "frame": "ego", "units": "m"},
                 "frames": [{"sample": "s0", "elements": [{"class": 7}]}, not json at all)");
  const ResultMeta a = read_result_meta(dir + "/a.json", FileKind::kPredictions);
  CHECK(a.frame == CoordinateFrame::kEgo);
  CHECK(a.bev_range == std::vector<double>{-15, -30, 15, 30});
  CHECK(a.classes == std::vector<std::string>{"divider"});
  write_text(dir + "/b.json",
             R"({"frames": [{"sample": "s0", "view": "F", "elements": []}],
                 "meta": {"bev_range": [-30, -30, 30, 30], "classes": ["x"], "frame": "view", "units": "m"}})");
  CHECK(read_result_meta(dir + "/b.json", FileKind::kPredictions).classes == std::vector<std::string>{"x"});
  write_text(dir + "/c.json", R"({"frames": []})");
  CHECK_THROWS_WITH(read_result_meta(dir + "/c.json", FileKind::kPredictions),
                    Catch::Contains("c.json") && Catch::Contains("missing \"meta\""));
  write_text(dir + "/d.json", R"({"meta": {"frame": "view"}})");
  CHECK_THROWS_WITH(read_result_meta(dir + "/d.json", FileKind::kPredictions), Catch::Contains("d.json: meta"));
}
