// Images from dataset files: the reduced decode, the resize policy and its errors.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/data/image_loader.h"
#include "flexmap/geometry/camera.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::data;
namespace fs = std::filesystem;

TEST_CASE("the reduced decode factor covers the output size and divides the image", "[data]") {
  CHECK(reduced_decode_factor(1600, 900, 294, 518) == 2);
  CHECK(reduced_decode_factor(1600, 900, 84, 294) == 4);
  CHECK(reduced_decode_factor(1600, 900, 112, 196) == 4);  // 1/8 = 200 x 112.5 does not divide
  CHECK(reduced_decode_factor(1600, 896, 112, 196) == 8);
  CHECK(reduced_decode_factor(1600, 900, 900, 1600) == 1);
}

TEST_CASE("an image is resized with x and y scaled independently, reduced or not", "[data]") {
  const std::string dir = testing::temp_dir("image_loader");
  // Smooth content, so that the JPEG's and the reductions' errors stay small.
  cv::Mat bgr(900, 1600, CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      bgr.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uint8_t>(x * 255 / 1599), static_cast<uint8_t>(y * 255 / 899), 128);
    }
  }
  const std::string path = dir + "/a.jpg";
  REQUIRE(cv::imwrite(path, bgr, {cv::IMWRITE_JPEG_QUALITY, 95}));
  const cv::Mat full = load_resized_image(path, 1600, 900, 294, 518, false, "sample x");
  const cv::Mat reduced = load_resized_image(path, 1600, 900, 294, 518, true, "sample x");
  REQUIRE(full.rows == 294);
  REQUIRE(full.cols == 518);
  REQUIRE(reduced.size() == full.size());
  // The file's blue grows with x: channel 2 of the RGB result; its red is the constant 128.
  CHECK(full.at<cv::Vec3b>(100, 517)[2] > 240);
  CHECK(full.at<cv::Vec3b>(100, 0)[2] < 15);
  CHECK(std::abs(full.at<cv::Vec3b>(100, 0)[0] - 128) <= 2);
  cv::Mat diff;
  cv::absdiff(full, reduced, diff);
  CHECK(cv::mean(diff)[0] < 1.5);
  // The gradient's value at output column u is that of input column (u + 0.5) * 1600 / 518 - 0.5.
  const double expected = ((300 + 0.5) * 1600.0 / 518.0 - 0.5) * 255.0 / 1599.0;
  CHECK(std::abs(full.at<cv::Vec3b>(50, 300)[2] - expected) < 3.0);
  fs::remove_all(dir);
}

TEST_CASE("the crop policy: AV2's portrait and landscape cameras fitted to one size, intrinsics following", "[data]") {
  // Landscape 2048 x 1550 -> 518 x 294: scaled by 518 / 2048 to 518 x 392, 49 rows cut at the top.
  const ImageFit land = fit_crop(2048, 1550, 294, 518, 0.5);
  CHECK(land.scaled_w == 518);
  CHECK(land.scaled_h == 392);
  CHECK(land.crop_x == 0);
  CHECK(land.crop_y == 49);
  // Portrait 1550 x 2048: scaled by 518 / 1550 to 518 x 684, 195 rows cut at the top (390 in all).
  const ImageFit portrait = fit_crop(1550, 2048, 294, 518, 0.5);
  CHECK(portrait.scaled_w == 518);
  CHECK(portrait.scaled_h == 684);
  CHECK(portrait.crop_y == 195);
  CHECK(fit_crop(1550, 2048, 294, 518, 1.0).crop_y == 390);
  CHECK(fit_crop(1550, 2048, 294, 518, 0.0).crop_y == 0);
  // The horizontal FOV is kept: the fitted intrinsics of the fixture's front camera.
  geometry::Intrinsics k;
  k.fx = k.fy = 1776.04;
  k.cx = 777.99;
  k.cy = 1013.52;
  k.width = 1550;
  k.height = 2048;
  const geometry::Intrinsics f = portrait.apply(k);
  CHECK(f.width == 518);
  CHECK(f.height == 294);
  CHECK(geometry::horizontal_fov(f).total() == Approx(geometry::horizontal_fov(k).total()).epsilon(1e-12));
  CHECK(f.cy == Approx(1013.52 * 684.0 / 2048.0 - 195).margin(1e-9));
  // Pixels follow the intrinsics: a bright dot at a projected point lands where the fitted
  // intrinsics project it, in the decoded, scaled and cropped image (reduced decode on and off).
  const std::string dir = testing::temp_dir("image_crop");
  const Eigen::Vector3d p(1.2, 3.5, 20.0);  // camera frame
  const auto uv = geometry::project(k, p);
  REQUIRE(uv);
  cv::Mat bgr(2048, 1550, CV_8UC3, cv::Scalar(0, 0, 0));
  // Sub-pixel centre (4 fractional bits); pixel i covers [i, i + 1], so its centre is i + 0.5.
  cv::circle(bgr,
             cv::Point(static_cast<int>(std::lround((uv->x() - 0.5) * 16)),
                       static_cast<int>(std::lround((uv->y() - 0.5) * 16))),
             12 * 16, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA, 4);
  const std::string path = dir + "/portrait.jpg";
  REQUIRE(cv::imwrite(path, bgr, {cv::IMWRITE_JPEG_QUALITY, 98}));
  const auto expected = geometry::project(f, p);
  for (const bool reduced : {false, true}) {
    const cv::Mat out = load_fitted_image(path, portrait, reduced, "sample x");
    REQUIRE(out.rows == 294);
    REQUIRE(out.cols == 518);
    cv::Mat gray;
    cv::cvtColor(out, gray, cv::COLOR_RGB2GRAY);
    const cv::Moments m = cv::moments(gray);
    REQUIRE(m.m00 > 0);
    INFO("reduced " << reduced);
    CHECK(m.m10 / m.m00 + 0.5 == Approx(expected->x()).margin(0.3));  // pixel centres at +0.5
    CHECK(m.m01 / m.m00 + 0.5 == Approx(expected->y()).margin(0.3));
  }
  fs::remove_all(dir);
}

TEST_CASE("image errors name the sample and the file", "[data]") {
  const std::string dir = testing::temp_dir("image_loader_errors");
  CHECK_THROWS_WITH(
      load_resized_image(dir + "/missing.jpg", 1600, 900, 294, 518, true, "sample abc"),
      Catch::Contains("sample abc") && Catch::Contains("missing.jpg") && Catch::Contains("missing image"));
  const std::string bad = dir + "/bad.jpg";
  std::ofstream(bad) << "not a jpeg";
  CHECK_THROWS_WITH(load_resized_image(bad, 1600, 900, 294, 518, true, "s"), Catch::Contains("cannot decode"));
  const std::string small = dir + "/small.jpg";
  cv::imwrite(small, cv::Mat(450, 800, CV_8UC3, cv::Scalar(1, 2, 3)));
  CHECK_THROWS_WITH(load_resized_image(small, 1600, 900, 294, 518, false, "s"),
                    Catch::Contains("image is 800 x 450, expected 1600 x 900"));
  fs::remove_all(dir);
}
