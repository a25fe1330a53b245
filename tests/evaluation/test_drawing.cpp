#include <opencv2/imgcodecs.hpp>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/drawing.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"
#include "support/fixtures.h"
#include "support/test_cameras.h"

using namespace flexmap;
using namespace flexmap::evaluation;
using namespace flexmap::testing;

namespace {
bool is_white(const cv::Mat& img, int row, int col) { return img.at<cv::Vec3b>(row, col) == cv::Vec3b(255, 255, 255); }
}  // namespace

TEST_CASE("BEV drawing puts GT and predictions where they are", "[evaluation][drawing]") {
  const DrawSettings s;  // 60 m at 8 px/m: 480 x 480
  const ResultFrame gt = frame("s0", "F", {element(2, segment(10, -20, 10, 20))});
  const ResultFrame pred =
      frame("s0", "F", {element(0, segment(-10, -20, -10, 20), 0.9), element(1, segment(20, -20, 20, 20), 0.1)});
  const cv::Mat img = draw_bev_view(gt, &pred, s);
  REQUIRE(img.rows == 480);
  REQUIRE(img.cols == 480);
  // x = 10 m -> column 320; x = -10 m -> column 160; y = 0 -> row 240.
  CHECK_FALSE(is_white(img, 240, 320));
  CHECK_FALSE(is_white(img, 240, 160));
  CHECK(is_white(img, 240, 400));  // the 0.1-score prediction (x = 20 m) is not drawn
  CHECK(is_white(img, 240, 240 + 40));
}

TEST_CASE("camera picture projects ground points and the scene map needs poses", "[evaluation][drawing]") {
  ResultFrame gt = frame("s0", "F", {element(0, segment(0, 5, 0, 40))});  // straight ahead
  gt.camera = testing::make_camera("F", 0, {0, 0, 1.5});
  const cv::Mat img = draw_camera_view(gt, nullptr, cv::Mat(), DrawSettings{});
  REQUIRE(img.cols == 800);
  REQUIRE(img.rows == 600);
  // A ground line straight ahead projects onto the centre column below the horizon (row 300).
  CHECK(img.at<cv::Vec3b>(380, 400) != cv::Vec3b(200, 200, 200));
  CHECK(img.at<cv::Vec3b>(380, 600) == cv::Vec3b(200, 200, 200));
  ResultFrame no_cam = frame("s0", "F", {});
  CHECK_THROWS_WITH(draw_camera_view(no_cam, nullptr, cv::Mat(), DrawSettings{}), Catch::Contains("\"camera\""));

  ResultFrame a = gt, b = gt;
  b.sample = "s1";
  a.ego_pose = geometry::Rigid3::from_yaw(0, {0, 0, 0});
  b.ego_pose = geometry::Rigid3::from_yaw(0, {30, 0, 0});
  const cv::Mat map = draw_scene_map({{&a}, {&b}}, {{nullptr}, {nullptr}}, DrawSettings{});
  // From x = -5 to 75 m, y -5 to 5 m at 8 px/m, below a legend band of 24 + 16 * 3 px.
  CHECK(map.cols == Approx(80 * 8).margin(2));
  CHECK(map.rows == Approx(10 * 8 + 72).margin(2));
  // The ego positions (x = 0 and 30 m, y = 0) are marked: row 72 + 5 * 8, columns 5 * 8 and 35 * 8.
  CHECK(map.at<cv::Vec3b>(72 + 40, 40) == cv::Vec3b(0, 0, 0));
  CHECK(map.at<cv::Vec3b>(72 + 40, 280) == cv::Vec3b(0, 0, 0));
  CHECK_THROWS_WITH(draw_scene_map({{&gt}}, {{nullptr}}, DrawSettings{}), Catch::Contains("ego_pose"));
  const std::string path = testing::temp_dir("drawing") + "/map.png";
  write_png(path, map);
  const cv::Mat back = cv::imread(path);
  CHECK(back.cols == map.cols);
  CHECK(cv::norm(back, map, cv::NORM_INF) == 0);
}
