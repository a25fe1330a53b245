#include "flexmap/core/error.h"
#include "flexmap/evaluation/ego_predictions.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/test_cameras.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {

// Level cameras at the ego origin, 90 deg horizontal FOV (fx = cx = 400, width 800).
ResultFile gt_file() {
  ResultFrame f = frame("s0", "F", {});
  f.camera = make_camera("F", 0, Eigen::Vector3d::Zero());
  ResultFrame b = frame("s0", "B", {});
  b.camera = make_camera("B", M_PI, Eigen::Vector3d::Zero());
  return file({f, b}, "gt.json");
}

ResultFile ego_file(std::vector<ResultElement> elements) {
  ResultFile e = file({frame("s0", "", std::move(elements))}, "ego.json");
  e.meta.frame = CoordinateFrame::kEgo;
  return e;
}

}  // namespace

TEST_CASE("ego-frame predictions are rotated into the view and FOV-clipped", "[evaluation][ego]") {
  // A line ahead (ego x 5..25) and a lateral line at x = 10 (y -20..20), cut by the 45 deg FOV
  // edges at y = +-10. In the front view (+y forward, +x right = ego -y).
  const auto ego = ego_file({element(0, segment(5, 0, 25, 0, 2), 0.8), element(2, segment(10, -20, 10, 20, 2), 0.6)});
  const ResultFile views = ego_predictions_to_views(ego, gt_file(), {"F", "B"}, geometry::GtOptions{}, 1);
  REQUIRE(views.frames.size() == 2);
  const ResultFrame& f = views.frames[0];
  CHECK(f.view == "F");
  REQUIRE(f.elements.size() == 2);
  CHECK(f.elements[0].cls == 0);
  CHECK(f.elements[0].score == 0.8);
  CHECK((f.elements[0].points.front() - Eigen::Vector2d(0, 5)).norm() < 1e-6);
  CHECK((f.elements[0].points.back() - Eigen::Vector2d(0, 25)).norm() < 1e-6);
  CHECK(f.elements[1].score == 0.6);
  CHECK((f.elements[1].points.front() - Eigen::Vector2d(10, 10)).norm() < 1e-6);  // ego y = -10
  CHECK((f.elements[1].points.back() - Eigen::Vector2d(-10, 10)).norm() < 1e-6);  // ego y = +10
  // Nothing of it is behind the ego: the back view is empty.
  CHECK(views.frames[1].view == "B");
  CHECK(views.frames[1].elements.empty());
}

TEST_CASE("ego-frame predictions equal to the GT source score AP 1", "[evaluation][ego]") {
  const geometry::Polyline crossing = {{8, -2}, {12, -2}, {12, 2}, {8, 2}, {8, -2}};
  std::vector<geometry::MapElement> src = {
      {0, segment(5, -3, 25, -3, 2), false, -1}, {1, crossing, true, -1}, {2, segment(-20, 6, 20, 6, 2), false, -1}};
  ResultFile gt = gt_file();
  for (ResultFrame& f : gt.frames) {
    for (const auto& v : geometry::ego_elements_to_view(src, *f.camera, geometry::GtOptions{})) {
      f.elements.push_back(element(v.cls, v.points));
    }
  }
  const auto ego =
      ego_file({element(0, src[0].points, 0.9), element(1, crossing, 0.8), element(2, src[2].points, 0.7)});
  const ResultFile views = ego_predictions_to_views(ego, gt, {"F", "B"}, geometry::GtOptions{}, 2);
  CHECK(geometry::is_closed(views.frames[0].elements[1].points));  // the crossing stays a ring
  EvalOptions o;
  o.miou("off");
  const auto r = evaluate(gt, views, {{"front_back", {"F", "B"}}}, o, {-30, -30, 30, 30});
  CHECK(*r.configs[0].map == Approx(1.0));
  CHECK(r.configs[0].overall[2].num_dets == 2);  // the boundary is seen by both views
}

TEST_CASE("ego-frame conversion errors name the frame and the missing field", "[evaluation][ego]") {
  ResultFile gt = gt_file();
  CHECK_THROWS_WITH(ego_predictions_to_views(file({}, "ego.json"), gt, {"F"}, geometry::GtOptions{}, 1),
                    Catch::Contains("expected an ego-frame prediction file"));
  ResultFile none = ego_file({});
  none.frames[0].sample = "other";
  CHECK_THROWS_WITH(ego_predictions_to_views(none, gt, {"F"}, geometry::GtOptions{}, 1),
                    Catch::Contains("sample other has no ground-truth frame"));
  gt.frames.push_back(frame("s1", "F", {}));
  gt.frames.back().camera = gt.frames[0].camera;
  CHECK_THROWS_WITH(ego_predictions_to_views(ego_file({}), gt, {"F"}, geometry::GtOptions{}, 1),
                    Catch::Contains("sample s1 has no prediction frame"));
  gt.frames.back().camera.reset();
  CHECK_THROWS_WITH(ego_predictions_to_views(ego_file({}), gt, {"F"}, geometry::GtOptions{}, 1),
                    Catch::Contains("s1/F") && Catch::Contains("\"camera\""));
}
