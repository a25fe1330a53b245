#include <cmath>
#include <random>

#include "flexmap/core/error.h"
#include "flexmap/geometry/view_frame.h"
#include "support/catch.h"
#include "support/test_cameras.h"

using namespace flexmap::geometry;
using flexmap::testing::make_camera;

namespace {
constexpr double kTol = 1e-12;

bool region_contains(const FovHalfPlanes& fov, const Eigen::Vector2d& p) {
  for (const auto& hp : fov.planes)
    if (!hp.contains(p)) return false;
  return !fov.empty;
}
}  // namespace

TEST_CASE("ego -> view rotation of front rear and left cameras", "[geometry][view]") {
  // Front: view +y = ego +x, view +x = ego -y. 10 m ahead and 2 m left -> (-2, 10).
  const Eigen::Matrix2d front = ego_to_view(make_camera("F", 0, {1.5, 0, 1.6}));
  CHECK((front * Eigen::Vector2d(10, 2) - Eigen::Vector2d(-2, 10)).norm() < kTol);
  // Rear camera (looking along ego -x): a point 10 m behind and 2 m left of the ego is 10 m in
  // front of the camera and 2 m to its right; a point ahead of the ego is behind it.
  const CameraModel rear = make_camera("B", M_PI, {-1, 0, 1.6});
  const Eigen::Matrix2d back = ego_to_view(rear);
  CHECK((back * Eigen::Vector2d(-10, 2) - Eigen::Vector2d(2, 10)).norm() < kTol);
  CHECK((back * Eigen::Vector2d(10, 0) - Eigen::Vector2d(0, -10)).norm() < kTol);
  CHECK(std::abs(wrap_angle(view_yaw(rear)) - M_PI) < kTol);
  // A proper rotation: R^T R = I, det +1.
  CHECK((back.transpose() * back - Eigen::Matrix2d::Identity()).norm() < kTol);
  CHECK(back.determinant() == Approx(1).margin(kTol));
  // Left camera (yaw +90 deg): ego +x (forward) is to its right.
  const Eigen::Matrix2d left = ego_to_view(make_camera("FL", M_PI / 2, {1, 1, 1.6}));
  CHECK((left * Eigen::Vector2d(5, 10) - Eigen::Vector2d(5, 10)).norm() < kTol);
  // Pitch does not change the view frame (the axis is projected onto the ground).
  const Eigen::Matrix2d pitched = ego_to_view(make_camera("F", 0, {1.5, 0, 1.6}, 400, 400, 800, 0.3));
  CHECK((pitched - front).norm() < kTol);
}

TEST_CASE("a camera looking straight down has no view frame", "[geometry][view]") {
  const CameraModel down = make_camera("D", 0, {0, 0, 2}, 400, 400, 800, M_PI / 2);
  CHECK_THROWS_AS(ego_to_view(down), flexmap::Error);
}

TEST_CASE("FOV region of a level camera is the wedge of its half-angles", "[geometry][view]") {
  // fx = 400, cx = 400, W = 800: half-angles 45 deg; apex at the camera (1.5, 0).
  const CameraModel cam = make_camera("F", 0, {1.5, 0, 1.6});
  const Polyline region = fov_region(cam, 60);
  REQUIRE(is_closed(region));
  // Triangle (1.5, 0), (60, -58.5), (60, 58.5): area 58.5^2.
  CHECK(signed_area(region) == Approx(58.5 * 58.5).margin(1e-9));
  const FovHalfPlanes fov = fov_half_planes(cam);
  CHECK(region_contains(fov, {10, 8.4}));
  CHECK_FALSE(region_contains(fov, {10, 8.6}));
  CHECK(region_contains(fov, {10, -8.4}));
  CHECK_FALSE(region_contains(fov, {1.0, 0}));  // behind the camera
  // Off-centre principal point cx = 200: left half-angle atan(0.5), right atan(1.5).
  const FovHalfPlanes asym = fov_half_planes(make_camera("F", 0, {1.5, 0, 1.6}, 400, 200, 800));
  CHECK(region_contains(asym, {11.5, 4.9}));
  CHECK_FALSE(region_contains(asym, {11.5, 5.1}));
  CHECK(region_contains(asym, {11.5, -14.9}));
  CHECK_FALSE(region_contains(asym, {11.5, -15.1}));
}

TEST_CASE("FOV region = ground points that project between the image side edges", "[geometry][view]") {
  // A pitched, rolled and yawed camera: compare the region with projecting each ground point.
  const CameraModel cam = make_camera("FR", -0.9, {1.2, -0.8, 1.6}, 350, 300, 800, 0.25, 0.1);
  const FovHalfPlanes fov = fov_half_planes(cam);
  const Rigid3 ego_to_cam = cam.cam_to_ego.inverse();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-60, 60);
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d p(coord(rng), coord(rng));
    const Eigen::Vector3d p_cam = ego_to_cam.apply(Eigen::Vector3d(p.x(), p.y(), 0));
    const bool expected = in_horizontal_fov(cam.intrinsics, p_cam);
    const auto uv = project(cam.intrinsics, p_cam);
    // Skip points within 1e-6 px-equivalent of an edge.
    if (uv && (std::abs(uv->x()) < 1e-6 || std::abs(uv->x() - 800) < 1e-6)) continue;
    CHECK(region_contains(fov, p) == expected);
    inside += expected;
  }
  CHECK(inside > 100);
}

TEST_CASE("clip_convex cuts a convex polygon by a half-plane", "[geometry][view]") {
  const Polyline square{{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const Polyline half = clip_convex(square, HalfPlane{{1, 0}, 1});  // x >= 1
  CHECK(signed_area(half) == Approx(2).margin(kTol));
  CHECK(clip_convex(square, HalfPlane{{1, 0}, 5}).empty());
}

TEST_CASE("project_ground_points gives the pixels of ground points as runs in front of the camera",
          "[geometry][view]") {
  // A rear camera 1.5 m up at the ego origin, f = 400, principal point (400, 300): the view frame's
  // +y is its optical axis, so view (x, y) lies x m right of and y m ahead of the camera.
  const auto cam = make_camera("CAM_BACK", M_PI, {0, 0, 1.5});
  const auto runs = project_ground_points(cam, {{0, 10}, {2, 20}, {0, -5}, {0, 0.2}, {-1, 5}, {1, 4}}, 0.5);
  REQUIRE(runs.size() == 2);  // (0, -5) is behind, (0, 0.2) too close: they end the first run
  REQUIRE(runs[0].size() == 2);
  REQUIRE(runs[1].size() == 2);
  CHECK(std::abs(runs[0][0].x() - 400) < 1e-9);
  CHECK(std::abs(runs[0][0].y() - (300 + 400 * 1.5 / 10)) < 1e-9);
  CHECK(std::abs(runs[0][1].x() - (400 + 400 * 2.0 / 20)) < 1e-9);  // right of the axis -> larger u
  CHECK(std::abs(runs[1][1].y() - (300 + 400 * 1.5 / 4)) < 1e-9);
  CHECK(project_ground_points(cam, {}, 0.5).empty());
}
