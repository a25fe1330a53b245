#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/camera.h"
#include "support/catch.h"
#include "support/test_cameras.h"

using namespace flexmap::geometry;

namespace {
constexpr double kTol = 1e-12;

Intrinsics make_k(double fx, double cx, double width) {
  Intrinsics k;
  k.fx = k.fy = fx;
  k.cx = cx;
  k.cy = 300;
  k.width = width;
  k.height = 600;
  return k;
}
}  // namespace

TEST_CASE("horizontal FOV from intrinsics and image width", "[geometry][camera]") {
  // Centred principal point: symmetric half-angles atan(400 / 500).
  const HorizontalFov fov = horizontal_fov(make_k(500, 400, 800));
  CHECK(fov.left == Approx(std::atan(0.8)).margin(kTol));
  CHECK(fov.right == Approx(std::atan(0.8)).margin(kTol));
  // Off-centre cx: left atan(200 / 500), right atan(600 / 500).
  const HorizontalFov asym = horizontal_fov(make_k(500, 200, 800));
  CHECK(asym.left == Approx(std::atan(0.4)).margin(kTol));
  CHECK(asym.right == Approx(std::atan(1.2)).margin(kTol));
  CHECK(asym.total() == Approx(std::atan(0.4) + std::atan(1.2)).margin(kTol));
  // nuScenes-like front camera: fx 1266.4, cx 816.3, W 1600 -> about 64.6 deg in total.
  const HorizontalFov nus = horizontal_fov(make_k(1266.4, 816.3, 1600));
  CHECK(nus.total() * 180 / M_PI == Approx(64.6).margin(0.1));
}

TEST_CASE("pinhole projection", "[geometry][camera]") {
  const Intrinsics k = make_k(500, 400, 800);
  const auto uv = project(k, Eigen::Vector3d(1.0, 0.5, 2.0));
  REQUIRE(uv.has_value());
  CHECK(uv->x() == Approx(650).margin(kTol));                      // 500 * 0.5 + 400
  CHECK(uv->y() == Approx(425).margin(kTol));                      // 500 * 0.25 + 300
  CHECK_FALSE(project(k, Eigen::Vector3d(1, 0, 0)).has_value());   // on the camera plane
  CHECK_FALSE(project(k, Eigen::Vector3d(1, 0, -2)).has_value());  // behind
  CHECK_THROWS_AS(project(k, Eigen::Vector3d(NAN, 0, 1)), flexmap::Error);
  // The right image edge u = 800 is x / z = 0.8; inside, just outside, and behind.
  CHECK(in_horizontal_fov(k, Eigen::Vector3d(0.8 - 1e-9, 5.0, 1.0)));
  CHECK_FALSE(in_horizontal_fov(k, Eigen::Vector3d(0.8 + 1e-6, 0.0, 1.0)));
  CHECK_FALSE(in_horizontal_fov(k, Eigen::Vector3d(0.0, 0.0, -1.0)));
}

TEST_CASE("intrinsics from a matrix with scaling and validation", "[geometry][camera]") {
  Eigen::Matrix3d m;
  m << 1266.4, 0, 816.3, 0, 1266.4, 491.5, 0, 0, 1;
  const Intrinsics k = Intrinsics::from_matrix(m, 1600, 900);
  CHECK(k.fx == 1266.4);
  CHECK(k.cy == 491.5);
  const Intrinsics half = k.scaled(0.5, 0.5);
  CHECK(half.fx == Approx(633.2).margin(kTol));
  CHECK(half.width == Approx(800).margin(kTol));
  // Scaling keeps the FOV.
  CHECK(horizontal_fov(half).left == Approx(horizontal_fov(k).left).margin(kTol));

  CHECK_THROWS_AS(make_k(0, 400, 800).validate(), flexmap::Error);
  CHECK_THROWS_AS(make_k(NAN, 400, 800).validate(), flexmap::Error);
  CHECK_THROWS_AS(make_k(500, 400, 0).validate(), flexmap::Error);
  CHECK_THROWS_AS(make_k(500, 900, 800).validate(), flexmap::Error);  // cx outside the image
  CHECK_THROWS_WITH(make_k(-1, 400, 800).validate("CAM_FRONT"), Catch::Contains("CAM_FRONT"));
  m(2, 0) = 0.5;
  CHECK_THROWS_AS(Intrinsics::from_matrix(m, 1600, 900), flexmap::Error);
}

TEST_CASE("camera extrinsics: optical axis and centre in the ego frame", "[geometry][camera]") {
  const CameraModel front = flexmap::testing::make_camera("F", 0.0, Eigen::Vector3d(1.5, 0, 1.6));
  CHECK((front.forward_ego() - Eigen::Vector3d::UnitX()).norm() < kTol);
  CHECK((front.center_ego() - Eigen::Vector3d(1.5, 0, 1.6)).norm() < kTol);
  // OpenCV x (right) is ego -y for the front camera.
  CHECK((front.cam_to_ego.rotate(Eigen::Vector3d::UnitX()) + Eigen::Vector3d::UnitY()).norm() < kTol);
  const CameraModel back = flexmap::testing::make_camera("B", M_PI, Eigen::Vector3d(-1, 0, 1.6));
  CHECK((back.forward_ego() + Eigen::Vector3d::UnitX()).norm() < kTol);
}
