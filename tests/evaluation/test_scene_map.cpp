// Scene-level mIoU over scene maps (flexmap/evaluation/scene_map.h).
#include <cmath>
#include <thread>

#include "flexmap/evaluation/scene_map.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/test_cameras.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {

// A front view (camera yaw 0) of sample `s` in scene `scene`, the ego at (x, 0) heading +x.
ResultFrame posed(const std::string& s, const std::string& scene, double x, std::vector<ResultElement> elements) {
  ResultFrame f = frame(s, "F", std::move(elements));
  f.camera = make_camera("F", 0.0, Eigen::Vector3d(1.0, 0.0, 1.5));
  f.ego_pose = geometry::Rigid3::from_yaw(0.0, Eigen::Vector3d(x, 0.0, 0.0));
  f.scene = scene;
  return f;
}

std::vector<std::vector<const ResultFrame*>> samples_of(const std::vector<ResultFrame>& frames) {
  std::vector<std::vector<const ResultFrame*>> out;
  for (const auto& f : frames) out.push_back({&f});
  return out;
}

const std::vector<double> kBev = {-30, -30, 30, 30};

}  // namespace

TEST_CASE("scene map: a line seen by two samples counts once, at its place in the map", "[evaluation][miou][scene]") {
  // The ego drives 10 m along +x between the samples. A divider 3 m to the left of the road
  // (global y = 3) from x = 5 to x = 25: in the view frame (+y forward, +x right) of the first
  // sample it spans view y 5..25 at x = -3, of the second y -5..15.
  const std::vector<ResultFrame> gt = {posed("a", "sc", 0, {element(0, segment(-3, 5, -3, 25))}),
                                       posed("b", "sc", 10, {element(0, segment(-3, -5, -3, 15))})};
  MiouSettings s;  // 0.3 m/px, 7 px strokes
  SceneMapMiou exact(samples_of(gt), kBev, s);
  REQUIRE(exact.note().empty());
  CHECK(exact.num_scenes() == 1);
  exact.add_sample(1, {&gt[1]});
  exact.add_sample(0, {&gt[0]});
  const auto r = exact.result();
  CHECK(*r.iou[0] == Approx(1.0));
  // One 20 m line in the map: about 67 px long x 7 px (+ caps); the two samples' own rasters
  // would count it twice.
  CHECK(r.union_px[0] >= 66 * 7);
  CHECK(r.union_px[0] <= 74 * 7 + 10);
  CHECK_FALSE(r.iou[1].has_value());

  // Predictions right in sample a, 2 m off in sample b: b's line lands beside the map's line.
  const std::vector<ResultFrame> pred = {posed("a", "sc", 0, {element(0, segment(-3, 5, -3, 25), 0.9)}),
                                         posed("b", "sc", 10, {element(0, segment(-5, -5, -5, 15), 0.9)})};
  SceneMapMiou off(samples_of(gt), kBev, s);
  off.add_sample(0, {&pred[0]});
  off.add_sample(1, {&pred[1]});
  const auto o = off.result();
  CHECK(o.intersection[0] == r.union_px[0]);  // the GT line is fully covered by a's prediction
  CHECK(*o.iou[0] < 0.6);                     // b's line (2 m = 6.7 px away) adds its own pixels
  CHECK(*o.iou[0] > 0.4);
}

TEST_CASE("scene map: scenes are separate maps, order and threads do not matter", "[evaluation][miou][scene]") {
  std::vector<ResultFrame> gt, pred;
  for (int k = 0; k < 12; ++k) {
    const std::string scene = k < 6 ? "one" : "two";
    const double x = 8.0 * (k % 6) + (k < 6 ? 0 : 5000);  // scene two is 5 km away
    gt.push_back(posed("s" + std::to_string(k), scene, x, {element(2, segment(4, -20, 4, 20))}));
    pred.push_back(posed("s" + std::to_string(k), scene, x,
                         {element(2, segment(4.5, -20, 4.5, 20), 0.8), element(0, segment(0, 0, 0, 9), 0.1)}));
  }
  MiouSettings s;
  SceneMapMiou in_order(samples_of(gt), kBev, s);
  CHECK(in_order.num_scenes() == 2);
  for (size_t i = 0; i < gt.size(); ++i) in_order.add_sample(i, {&pred[i]});
  const auto a = in_order.result();
  SceneMapMiou threaded(samples_of(gt), kBev, s);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = static_cast<size_t>(t); i < gt.size(); i += 3)
        threaded.add_sample(gt.size() - 1 - i, {&pred[gt.size() - 1 - i]});
    });
  }
  for (auto& th : threads) th.join();
  const auto b = threaded.result();
  CHECK(a.intersection == b.intersection);
  CHECK(a.union_px == b.union_px);
  // 0.5 m = 1.7 px off with 7 px strokes: the rasters overlap on 5 of 9 px across.
  CHECK(*a.iou[2] == Approx(5.0 / 9.0).margin(0.03));
  CHECK_FALSE(a.iou[0].has_value());  // the class-0 prediction is below the score threshold
  // Each scene's map is its own: one of them alone gives half of the counts.
  std::vector<ResultFrame> first(gt.begin(), gt.begin() + 6);
  SceneMapMiou one(samples_of(first), kBev, s);
  for (size_t i = 0; i < first.size(); ++i) one.add_sample(i, {&pred[i]});
  CHECK(one.result().union_px[2] * 2 == a.union_px[2]);
}

TEST_CASE("scene map: missing metadata is a note, absurd extents an error naming the scene",
          "[evaluation][miou][scene]") {
  std::vector<ResultFrame> gt = {posed("a", "sc", 0, {}), posed("b", "sc", 10, {})};
  gt[1].scene.clear();
  SceneMapMiou no_scene(samples_of(gt), kBev, MiouSettings{});
  CHECK_THAT(no_scene.note(), Catch::Contains("b/F") && Catch::Contains("\"scene\""));
  gt[1].scene = "sc";
  gt[1].ego_pose.reset();
  CHECK_THAT(SceneMapMiou(samples_of(gt), kBev, MiouSettings{}).note(), Catch::Contains("\"ego_pose\""));
  gt[1].ego_pose = geometry::Rigid3::from_yaw(0.0, Eigen::Vector3d(1e6, 0.0, 0.0));  // a 1000 km jump
  std::vector<std::vector<const ResultFrame*>> samples = samples_of(gt);
  CHECK_THROWS_WITH(scene_canvas(samples, kBev, MiouSettings{}), Catch::Contains("scene 'sc'"));
  const SceneMapMiou far(samples, kBev, MiouSettings{});
  CHECK_THAT(far.note(), Catch::Contains("scene 'sc'") && Catch::Contains("pixels"));
}
