#include <cmath>
#include <thread>

#include "flexmap/core/error.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "flexmap/geometry/view_frame.h"
#include "support/catch.h"
#include "support/test_cameras.h"

using namespace flexmap::geometry;
using flexmap::geometry::GtOptions;
using flexmap::testing::make_camera;

namespace {
constexpr double kTol = 1e-9;

// Level cameras at the ego origin with 45 deg half-angles (fx = cx = 400, W = 800), so the FOV
// edges of the front camera are the ego lines y = +-x.
CameraModel front_camera() { return make_camera("CAM_FRONT", 0, {0, 0, 1.6}); }

double distance_to_polyline(const Eigen::Vector2d& p, const Polyline& line) {
  double best = INFINITY;
  for (size_t i = 1; i < line.size(); ++i) {
    const Eigen::Vector2d d = line[i] - line[i - 1];
    const double t = std::clamp((p - line[i - 1]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - (line[i - 1] + t * d)).norm());
  }
  return best;
}
}  // namespace

TEST_CASE("step 2: a line crossing the FOV edge keeps its visible part", "[geometry][gt]") {
  // Divider 10 m ahead from 20 m right to 20 m left: visible for |y| <= 10.
  const std::vector<MapElement> in{{kDivider, {{10, -20}, {10, 20}}, false, -1}};
  const std::vector<MapElement> fov = clip_to_fov(in, front_camera(), 100);
  REQUIRE(fov.size() == 1);
  CHECK(fov[0].source == 0);
  CHECK((fov[0].points.front() - Eigen::Vector2d(10, -10)).norm() < kTol);
  CHECK((fov[0].points.back() - Eigen::Vector2d(10, 10)).norm() < kTol);
  // Steps 3-4 on it: in the view frame the piece runs from x = +10 to x = -10 at y = 10.
  const std::vector<ViewElement> view = ego_elements_to_view(in, front_camera(), GtOptions());
  REQUIRE(view.size() == 1);
  CHECK_FALSE(view[0].closed);
  CHECK((view[0].points.front() - Eigen::Vector2d(10, 10)).norm() < kTol);
  CHECK((view[0].points.back() - Eigen::Vector2d(-10, 10)).norm() < kTol);
}

TEST_CASE("step 2: a crossing polygon cut by the FOV edge stays a closed ring", "[geometry][gt]") {
  // Square [8, 12] x [6, 10] cut by the left FOV edge y = x: the part with y > x (area 2) is cut off.
  const std::vector<MapElement> in{{kPedCrossing, {{8, 6}, {12, 6}, {12, 10}, {8, 10}, {8, 6}}, true, -1}};
  const std::vector<MapElement> fov = clip_to_fov(in, front_camera(), 100);
  REQUIRE(fov.size() == 1);
  CHECK(fov[0].area);
  CHECK(is_closed(fov[0].points));
  CHECK(std::abs(signed_area(fov[0].points)) == Approx(14).margin(kTol));
  for (const auto& p : fov[0].points) CHECK(p.y() <= p.x() + kTol);
  // Through the whole of steps 2-4: closed, 14 m^2, the input ring's orientation (counter-
  // clockwise here, as a crossing hole; reversed, clockwise, as an exterior), resampled to 20
  // points with the first repeated last.
  const std::vector<MapElement> cw{{kPedCrossing, reversed(in[0].points), true, -1}};
  const std::vector<ViewElement> view_cw = ego_elements_to_view(cw, front_camera(), GtOptions());
  REQUIRE(view_cw.size() == 1);
  CHECK(signed_area(view_cw[0].points) == Approx(-14).margin(kTol));
  std::vector<ViewElement> view = ego_elements_to_view(in, front_camera(), GtOptions());
  REQUIRE(view.size() == 1);
  CHECK(view[0].closed);
  CHECK(signed_area(view[0].points) == Approx(14).margin(kTol));
  resample_elements(view, 20);
  REQUIRE(view[0].points.size() == 20);
  CHECK((view[0].points.front() - view[0].points.back()).norm() < kTol);
}

TEST_CASE("step 3: a rear camera sees what is behind the ego rotated into its view", "[geometry][gt]") {
  const CameraModel rear = make_camera("CAM_BACK", M_PI, {-1, 0, 1.6});
  // Behind the ego (ego x = -15) from 5 m right to 5 m left, and a divider ahead (not visible).
  const std::vector<MapElement> in{{kDivider, {{-15, -5}, {-15, 5}}, false, -1},
                                   {kDivider, {{15, -5}, {15, 5}}, false, -1}};
  const std::vector<ViewElement> view = ego_elements_to_view(in, rear, GtOptions());
  REQUIRE(view.size() == 1);
  CHECK(view[0].source == 0);
  // Rear view: x_view = y_ego, y_view = -x_ego, so (-15, -5) -> (-5, 15) and (-15, 5) -> (5, 15).
  CHECK((view[0].points.front() - Eigen::Vector2d(-5, 15)).norm() < kTol);
  CHECK((view[0].points.back() - Eigen::Vector2d(5, 15)).norm() < kTol);
}

TEST_CASE("step 4: crop to bev_range then drop short pieces then resample", "[geometry][gt]") {
  GtOptions options;  // bev_range [-30, -30, 30, 30], min_piece_length 1 m
  // A divider straight ahead from the ego to 100 m: visible from the apex, cropped at y_view = 30.
  const std::vector<MapElement> in{{kDivider, {{0, 0}, {100, 0}}, false, -1},
                                   {kDivider, {{10, 9.5}, {10, 10.5}}, false, -1}};  // 0.5 m visible
  std::vector<ViewElement> view = ego_elements_to_view(in, front_camera(), options);
  REQUIRE(view.size() == 1);
  CHECK(polyline_length(view[0].points) == Approx(30).margin(kTol));
  CHECK((view[0].points.back() - Eigen::Vector2d(0, 30)).norm() < kTol);
  options.min_piece_length(0.2);
  CHECK(ego_elements_to_view(in, front_camera(), options).size() == 2);
  // Resampled to P points at equal spacing.
  resample_elements(view, 20);
  REQUIRE(view[0].points.size() == 20);
  for (size_t k = 1; k < 20; ++k)
    CHECK((view[0].points[k] - view[0].points[k - 1]).norm() == Approx(30.0 / 19).margin(kTol));
  // A custom bev_range crops the other way.
  const std::vector<ViewElement> narrow =
      crop_to_range(rotate_to_view(in, ego_to_view(front_camera())), {-12, 0, 5, 12}, 0.0);
  REQUIRE(narrow.size() == 2);
  CHECK(polyline_length(narrow[0].points) == Approx(12).margin(kTol));  // y_view in [0, 12]
  CHECK(polyline_length(narrow[1].points) == Approx(1).margin(kTol));   // x_view in [-10.5, -9.5]
}

TEST_CASE("full pipeline: a road block with a hole gives two closed boundary loops", "[geometry][gt]") {
  // Ego at global (500, 200) facing global +x; a road 10 x 10 block with a 4 x 4 hole, 15 m ahead.
  const Rigid3 pose = Rigid3::from_yaw(0.0, Eigen::Vector3d(500, 200, 0));
  MapLayers layers;
  layers.road_surfaces.push_back(
      {{{510, 195}, {520, 195}, {520, 205}, {510, 205}}, {{{513, 198}, {517, 198}, {517, 202}, {513, 202}}}});
  const std::vector<ViewElement> view = build_view_gt(layers, pose, front_camera(), GtOptions(), 20, "sample 1");
  REQUIRE(view.size() == 2);
  double perimeters = 0;
  for (const ViewElement& e : view) {
    CHECK(e.cls == kBoundary);
    CHECK(e.closed);
    REQUIRE(e.points.size() == 20);
    CHECK((e.points.front() - e.points.back()).norm() < kTol);
    perimeters += polyline_length(e.points);  // corners are hit exactly only by chance: <= perimeter
  }
  CHECK(perimeters <= 40 + 16 + kTol);
  CHECK(perimeters > 0.9 * (40 + 16));
}

TEST_CASE("full pipeline: a hole cut by the FOV edge stays on the ring and the cut is no boundary", "[geometry][gt]") {
  const Rigid3 pose = Rigid3::identity();
  MapLayers layers;
  // Road x in [5, 25], y in [-4, 16] with a hole x in [8, 14], y in [4, 12]: the left FOV edge
  // y = x crosses both rings.
  const Polyline outer{{5, -4}, {25, -4}, {25, 16}, {5, 16}, {5, -4}};
  const Polyline hole{{8, 4}, {14, 4}, {14, 12}, {8, 12}, {8, 4}};
  layers.road_surfaces.push_back({outer, {hole}});
  GtOptions options;
  options.min_piece_length(0.0);
  const std::vector<ViewElement> view = build_view_gt(layers, pose, front_camera(), options, 50);
  const Eigen::Matrix2d to_ego = ego_to_view(front_camera()).transpose();
  REQUIRE(view.size() >= 2);
  for (const ViewElement& e : view) {
    CHECK_FALSE(e.closed);
    for (const auto& p_view : e.points) {
      const Eigen::Vector2d p = to_ego * p_view;
      CHECK(p.y() <= p.x() + kTol);                                                           // inside the FOV
      CHECK(std::min(distance_to_polyline(p, outer), distance_to_polyline(p, hole)) < kTol);  // on a ring
    }
  }
}

TEST_CASE("several cameras and threads give the same result", "[geometry][gt]") {
  const Rigid3 pose = Rigid3::from_yaw(0.3, Eigen::Vector3d(10, -4, 0));
  MapLayers layers;
  for (int i = -3; i <= 3; ++i) layers.dividers.push_back({{-80.0 + i, 10.0 * i}, {80.0 + i, 10.0 * i + 7}});
  layers.crossings.push_back({{{15, -3}, {19, -3}, {19, 3}, {15, 3}}, {}});
  layers.road_surfaces.push_back({{{-70, -12}, {70, -12}, {70, 12}, {-70, 12}}, {}});
  const std::vector<CameraModel> cams{front_camera(), make_camera("CAM_BACK", M_PI, {-1, 0, 1.6}),
                                      make_camera("CAM_FRONT_LEFT", 0.95, {1, 0.5, 1.6}, 400, 380, 800)};
  const auto reference = build_views_gt(layers, pose, cams, GtOptions(), 20);
  REQUIRE(reference.size() == 3);
  CHECK_FALSE(reference[0].empty());
  CHECK_FALSE(reference[1].empty());
  std::vector<std::thread> threads;
  std::vector<int> same(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      bool ok = true;
      for (int rep = 0; rep < 20; ++rep) {
        const auto again = build_views_gt(layers, pose, cams, GtOptions(), 20);
        for (size_t c = 0; c < again.size(); ++c) {
          ok = ok && again[c].size() == reference[c].size();
          for (size_t i = 0; ok && i < again[c].size(); ++i) ok = again[c][i].points == reference[c][i].points;
        }
      }
      same[t] = ok;
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) CHECK(same[t] == 1);
}

TEST_CASE("bad pipeline input throws flexmap::Error", "[geometry][gt]") {
  CHECK_THROWS_AS(ego_elements_to_view({{kDivider, {{0, 0}, {NAN, 1}}, false, -1}}, front_camera(), GtOptions()),
                  flexmap::Error);
  CHECK_THROWS_AS(ego_elements_to_view({{5, {{0, 0}, {1, 1}}, false, -1}}, front_camera(), GtOptions()),
                  flexmap::Error);
  CHECK_THROWS_AS(build_view_gt(MapLayers{}, Rigid3::identity(), front_camera(), GtOptions(), 1), flexmap::Error);
  CameraModel bad = front_camera();
  bad.intrinsics.fx = 0;
  CHECK_THROWS_WITH(build_view_gt(MapLayers{}, Rigid3::identity(), bad, GtOptions(), 20, "tok-9"),
                    Catch::Contains("tok-9") && Catch::Contains("CAM_FRONT"));
  CHECK_THROWS_AS(crop_to_range({}, {0, 0, 0, 1}, 1.0), flexmap::Error);
}
