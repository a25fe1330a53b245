#include <cmath>

#include "flexmap/evaluation/miou.h"
#include "flexmap/geometry/polyline.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/test_cameras.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {

ResultFrame with_camera(ResultFrame f, double yaw) {
  f.camera = make_camera(f.view, yaw, Eigen::Vector3d(1.0, 0.0, 1.5));
  return f;
}

MiouResult one_sample(const std::vector<ResultFrame>& gt, const std::vector<ResultFrame>& pred, MiouSettings s = {}) {
  std::vector<const ResultFrame*> g, p;
  for (const auto& f : gt) g.push_back(&f);
  for (const auto& f : pred) p.push_back(&f);
  return sample_miou({g}, {p}, s, 1);
}

}  // namespace

TEST_CASE("line thickness and the raster of a known line", "[evaluation][miou]") {
  MiouSettings s;  // 200 x 400 over 120 x 60 m: 0.3 m/px, 2 m -> 6.67 px -> a 7 px stroke
  CHECK(line_width_px(s) == Approx(2.0 / 0.3));
  CHECK(cv_thickness(s) == 6);
  // 60 m along x at y = 0: 200 px long, 7 px across, round caps add ~3.5 px at each end.
  const cv::Mat m = rasterize({segment(-30, 0, 30, 0, 2)}, s);
  const int n = cv::countNonZero(m);
  CHECK(n >= 200 * 7);
  CHECK(n <= 207 * 7 + 10);
  CHECK(cv::countNonZero(m.col(200)) == 7);
  s.line_width = 0.2;
  CHECK(cv_thickness(s) == 1);
  CHECK(cv::countNonZero(rasterize({segment(-30, 0, 30, 0, 2)}, s).col(200)) == 1);
  s.line_width = 2.0;
  // Row of y = 0 is the middle (row 100); column of x = 0 is 200.
  CHECK(m.at<uint8_t>(100, 200) == 1);
  CHECK(m.at<uint8_t>(100, 140) == 1);  // x = -18 m
  CHECK(m.at<uint8_t>(100, 50) == 0);   // x = -45 m, beyond the line
  CHECK(m.at<uint8_t>(110, 200) == 0);  // y = -3 m, beyond the half thickness
}

TEST_CASE("IoU of identical, disjoint and half-overlapping rasters", "[evaluation][miou]") {
  const ResultFrame g = with_camera(frame("s", "F", {element(0, segment(0, 10, 0, 25))}), 0);
  auto pred = [&](const geometry::Polyline& line, double score = 0.9) {
    return frame("s", "F", {element(0, line, score)});
  };
  auto r = one_sample({g}, {pred(segment(0, 10, 0, 25))});
  CHECK(*r.iou[0] == Approx(1.0));
  CHECK(*r.mean == Approx(1.0));
  CHECK_FALSE(r.iou[1].has_value());  // no GT and no prediction of class 1: left out
  r = one_sample({g}, {pred(segment(-20, 10, -20, 25))});
  CHECK(*r.iou[0] == 0.0);
  // Collinear, shifted by half the length L = 15 m = 50 px: with the 7 px stroke and its caps,
  // stroke areas w L + pi w^2 / 4 (round caps): IoU = (w L/2 + c) / (w 3L/2 + c), c = pi w^2 / 4.
  r = one_sample({g}, {pred(segment(0, 17.5, 0, 32.5))});
  const double w = 7, c = M_PI * w * w / 4, len = 50;
  CHECK(*r.iou[0] == Approx((w * len / 2 + c) / (w * 1.5 * len + c)).margin(0.015));
  // Below the score threshold the prediction is not drawn.
  r = one_sample({g}, {pred(segment(0, 10, 0, 25), 0.1)});
  CHECK(*r.iou[0] == 0.0);
}

TEST_CASE("a closed element is drawn closed, whichever vertex it starts at", "[evaluation][miou]") {
  const MiouSettings s;
  // A 10 m x 6 m crossing, resampled over its loop to 100 points (the first repeated last, as the
  // GT pipeline writes closed elements), and the same ring started at another vertex.
  const geometry::Polyline corners = {{5, -3}, {15, -3}, {15, 3}, {5, 3}};
  const auto ring = geometry::resample_ring(corners, 100);
  REQUIRE(ring.front() == ring.back());
  geometry::Polyline shifted(ring.begin() + 37, ring.end() - 1);
  shifted.insert(shifted.end(), ring.begin(), ring.begin() + 37);
  shifted.push_back(shifted.front());
  const cv::Mat a = rasterize({ring}, s), b = rasterize({shifted}, s);
  // Every side is drawn, the closing one included: the middle of each side is set.
  const auto pixel = [&](const cv::Mat& m, double x, double y) {
    return m.at<uint8_t>(static_cast<int>((30.0 - y) / 0.3), static_cast<int>((x + 60.0) / 0.3));
  };
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{10, -3}, {15, 0}, {10, 3}, {5, 0}}) {
    INFO(x << ", " << y);
    CHECK(pixel(a, x, y) == 1);
    CHECK(pixel(b, x, y) == 1);
  }
  // The same ring from another start: the same pixels, so IoU 1 (an open drawing left out a side).
  CHECK(cv::countNonZero(a != b) == 0);
  const ResultFrame g = with_camera(frame("s", "F", {element(1, ring)}), 0);
  const auto r = one_sample({g}, {frame("s", "F", {element(1, shifted, 0.9)})});
  CHECK(*r.iou[1] == 1.0);
}

TEST_CASE("views are moved to the ego frame and the GT is their union", "[evaluation][miou]") {
  Pose2 front = view_to_ego(*with_camera(frame("s", "F", {}), 0).camera);
  Pose2 back = view_to_ego(*with_camera(frame("s", "B", {}), M_PI).camera);
  Pose2 left = view_to_ego(*with_camera(frame("s", "L", {}), M_PI / 2).camera);
  CHECK((front.apply({0, 10}) - Eigen::Vector2d(10, 0)).norm() < 1e-9);
  CHECK((front.apply({3, 0}) - Eigen::Vector2d(0, -3)).norm() < 1e-9);  // view +x = right = ego -y
  CHECK((back.apply({0, 10}) - Eigen::Vector2d(-10, 0)).norm() < 1e-9);
  CHECK((left.apply({0, 10}) - Eigen::Vector2d(0, 10)).norm() < 1e-9);
  // GT in both views, the prediction only in the front one: IoU 1/2.
  const ResultFrame gf = with_camera(frame("s", "F", {element(2, segment(-5, 10, -5, 25))}), 0);
  const ResultFrame gb = with_camera(frame("s", "B", {element(2, segment(-5, 10, -5, 25))}), M_PI);
  const auto r =
      one_sample({gf, gb}, {frame("s", "F", {element(2, segment(-5, 10, -5, 25), 0.9)}), frame("s", "B", {})});
  CHECK(*r.iou[2] == Approx(0.5).margin(0.01));
}

TEST_CASE("views with ego poses are aligned through the global frame", "[evaluation][miou]") {
  // The back view was taken 5 m further forward (its ego is at x = 5): the same global line seen
  // from there is 5 m closer; aligned, it lands on the front view's GT.
  ResultFrame gf = with_camera(frame("s", "F", {element(0, segment(-3, 12, -3, 20))}), 0);
  ResultFrame gb = with_camera(frame("s", "B", {}), M_PI);
  gf.ego_pose = geometry::Rigid3::from_yaw(0.3, {100, 50, 0});
  gb.ego_pose = geometry::Rigid3::from_yaw(0.3, {100 + 5 * std::cos(0.3), 50 + 5 * std::sin(0.3), 0});
  // In B's view frame (+y = ego backwards, +x = ego left), the line ego x in [7, 15] at ego y 3 is
  // view y in [-15, -7] at view x 3.
  const auto r =
      one_sample({gf, gb}, {frame("s", "F", {}), frame("s", "B", {element(0, segment(3, -15, 3, -7), 0.9)})});
  CHECK(*r.iou[0] > 0.95);
  gb.camera.reset();
  CHECK_THROWS_WITH(one_sample({gf, gb}, {frame("s", "F", {}), frame("s", "B", {})}),
                    Catch::Contains("s/B") && Catch::Contains("camera"));
}
