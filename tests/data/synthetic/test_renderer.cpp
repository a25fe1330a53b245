#include <opencv2/core.hpp>

#include "flexmap/data/synthetic/renderer.h"
#include "flexmap/data/synthetic/rigs.h"
#include "support/catch.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;

namespace {

flexmap::geometry::CameraModel front_camera() {
  SyntheticOptions o;
  return make_camera(rig_cameras(o).front(), 112, 196);
}

}  // namespace

TEST_CASE("pixel_ground_point inverts the projection of ground points", "[data][synthetic]") {
  const auto cam = front_camera();
  const auto ego = flexmap::geometry::Rigid3::from_yaw(0.7, Eigen::Vector3d(120, 80, 0));
  const auto global_to_cam = (ego * cam.cam_to_ego).inverse();
  for (const Eigen::Vector2d& g : {Eigen::Vector2d(125, 85), Eigen::Vector2d(130, 83), Eigen::Vector2d(121, 95)}) {
    const auto uv = flexmap::geometry::project(cam.intrinsics, global_to_cam.apply(Eigen::Vector3d(g.x(), g.y(), 0)));
    REQUIRE(uv);
    Eigen::Vector2d back;
    REQUIRE(pixel_ground_point(cam, ego, (*uv)(0), (*uv)(1), back));
    CHECK((back - g).norm() < 1e-9);
  }
  Eigen::Vector2d unused;
  CHECK_FALSE(pixel_ground_point(cam, ego, 98, 10, unused));  // above the horizon
}

TEST_CASE("the visible ground box holds every ground hit within the render distance", "[data][synthetic]") {
  SyntheticOptions o;
  std::vector<flexmap::geometry::CameraModel> rig;
  for (const auto& c : rig_cameras(o)) rig.push_back(make_camera(c, 112, 196));
  const auto ego = flexmap::geometry::Rigid3::from_yaw(-1.2, Eigen::Vector3d(300, 200, 0));
  Eigen::Vector2d lo, hi;
  visible_ground_box({rig[0]}, ego, 50.0, 0.0, lo, hi);
  int tested = 0;
  for (double v = 57; v < 112; v += 3.7) {
    for (double u = 0; u <= 196; u += 7.3) {
      Eigen::Vector2d g;
      if (!pixel_ground_point(rig[0], ego, u, v, g)) continue;
      if ((g - (ego * rig[0].cam_to_ego).translation.head<2>()).norm() > 50.0) continue;
      ++tested;
      CHECK(g.x() >= lo.x() - 1e-6);
      CHECK(g.y() >= lo.y() - 1e-6);
      CHECK(g.x() <= hi.x() + 1e-6);
      CHECK(g.y() <= hi.y() + 1e-6);
    }
  }
  CHECK(tested > 100);
  // One camera sees a wedge: its box is much smaller than the whole rig's.
  Eigen::Vector2d lo6, hi6;
  visible_ground_box(rig, ego, 50.0, 0.0, lo6, hi6);
  CHECK((hi - lo).prod() < 0.6 * (hi6 - lo6).prod());
}

TEST_CASE("render_camera draws sky above the horizon and ground below with the requested gains", "[data][synthetic]") {
  RoadNetwork empty;  // terrain only
  SceneLook look;
  look.terrain = {100, 100, 100};
  look.sky_zenith = {50, 100, 200};
  look.sky_horizon = {180, 200, 220};
  look.fine_noise = look.coarse_noise = 0;
  look.fog_distance = 1e9;
  const auto cam = front_camera();
  const auto ego = flexmap::geometry::Rigid3::identity();
  const GroundTexture ground(empty, look, {0, 0}, 40.0, 0.1);
  PhotometricDraw ph;
  RenderSettings settings;
  settings.render_distance = 35.0;
  const cv::Mat a = render_camera(ground, look, cam, ego, ph, 1, settings);
  REQUIRE(a.rows == 112);
  REQUIRE(a.cols == 196);
  const auto bottom = a.at<cv::Vec3b>(110, 98), top = a.at<cv::Vec3b>(0, 98);
  CHECK(bottom[0] == 100);
  CHECK(bottom[2] == 100);
  CHECK(top[2] > top[0] + 30);  // blue sky
  // A red gain of 1.2 scales the ground's red channel only.
  ph.gain[0] = 1.2f;
  const cv::Mat b = render_camera(ground, look, cam, ego, ph, 1, settings);
  CHECK(b.at<cv::Vec3b>(110, 98)[0] == 120);
  CHECK(b.at<cv::Vec3b>(110, 98)[1] == 100);
  // Noise is seeded: the same seed repeats, another seed differs.
  ph.noise_sigma = 8;
  const cv::Mat n1 = render_camera(ground, look, cam, ego, ph, 5, settings);
  const cv::Mat n2 = render_camera(ground, look, cam, ego, ph, 5, settings);
  const cv::Mat n3 = render_camera(ground, look, cam, ego, ph, 6, settings);
  CHECK(cv::norm(n1, n2, cv::NORM_INF) == 0);
  CHECK(cv::norm(n1, n3, cv::NORM_INF) > 0);
  cv::Mat diff;
  cv::absdiff(n1, b, diff);
  CHECK(cv::mean(diff)[1] == Approx(8 * 0.798).epsilon(0.15));  // E|N(0, 8)| = 8 sqrt(2 / pi)
}
