#include "flexmap/data/synthetic/sample_drawing.h"
#include "support/catch.h"
#include "support/synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;

TEST_CASE("draw_bev puts an element where its view-frame coordinates say", "[data][synthetic]") {
  flexmap::geometry::ViewElement e;
  e.cls = flexmap::geometry::kBoundary;
  e.points = {{10.0, -20.0}, {10.0, 20.0}};  // a vertical line at x = 10 m
  const cv::Mat bev = draw_bev({e}, {-30, -30, 30, 30}, 300);
  REQUIRE(bev.rows == 300);
  // x = 10 m -> column (10 + 30) * 5 = 200; y = 0 -> row 150.
  const auto c = bev.at<cv::Vec3b>(150, 200);
  const auto want = class_color(flexmap::geometry::kBoundary);
  CHECK(c[1] == static_cast<uchar>(want[1]));
  CHECK(bev.at<cv::Vec3b>(150, 100)[1] > 200);  // background (light grey / white)
  CHECK(bev.at<cv::Vec3b>(150, 100)[0] > 200);
}

TEST_CASE("draw_sample stacks one row per view", "[data][synthetic]") {
  const SyntheticDataset ds(flexmap::testing::small_synthetic_options(2), Split::kTrain);
  const auto s = ds.sample(0, {{"CAM_FRONT", "CAM_BACK"}});
  const cv::Mat pic = draw_sample(s, ds.options().gt(), 100);
  CHECK(pic.rows == 2 * (100 + 4));
  // image (196 / 112 * 100 = 175 px) + 4 + overlay + 4 + BEV 100
  CHECK(pic.cols == 175 + 4 + 175 + 4 + 100);
  CHECK(pic.type() == CV_8UC3);
}
