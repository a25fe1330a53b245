#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/data/synthetic/rigs.h"
#include "flexmap/geometry/view_frame.h"
#include "support/catch.h"

using flexmap::Rng;
using namespace flexmap::data;
using namespace flexmap::data::synthetic;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

TEST_CASE("the nuScenes-like rig has the six streams at their yaws and FOVs", "[data][synthetic]") {
  SyntheticOptions o;
  const auto cams = rig_cameras(o);
  REQUIRE(cams.size() == 6);
  const std::vector<std::pair<std::string, double>> expected = {{"CAM_FRONT", 0},         {"CAM_FRONT_LEFT", 55},
                                                                {"CAM_FRONT_RIGHT", -55}, {"CAM_BACK", 180},
                                                                {"CAM_BACK_LEFT", 110},   {"CAM_BACK_RIGHT", -110}};
  for (size_t i = 0; i < cams.size(); ++i) {
    const auto cam = make_camera(cams[i], 294, 518);
    CHECK(cam.name == expected[i].first);
    CHECK(std::abs(flexmap::geometry::wrap_angle(flexmap::geometry::view_yaw(cam) - expected[i].second * kDeg)) < 1e-9);
    const double hfov = flexmap::geometry::horizontal_fov(cam.intrinsics).total() / kDeg;
    CHECK(hfov == Approx(cam.name == "CAM_BACK" ? 110.0 : 70.0).margin(1e-9));
    CHECK(cam.center_ego().z() == Approx(1.5).margin(0.1));
    CHECK(cam.intrinsics.width == 518);
    CHECK(cam.intrinsics.height == 294);
  }
}

TEST_CASE("rig intrinsics scale with the image size", "[data][synthetic]") {
  SyntheticOptions o;
  const auto c = rig_cameras(o).front();
  const auto big = make_camera(c, 294, 518), small = make_camera(c, 112, 196);
  CHECK(big.intrinsics.fx / small.intrinsics.fx == Approx(518.0 / 196.0).epsilon(1e-12));
  CHECK(small.intrinsics.cx == Approx(98.0));
  CHECK(small.intrinsics.cy == Approx(56.0));
  CHECK(small.intrinsics.fx == small.intrinsics.fy);
}

TEST_CASE("principal_row places the principal point: a top crop of a taller image", "[data][synthetic]") {
  SyntheticOptions o;
  const auto c = rig_cameras(o).front();  // level CAM_FRONT, 70 deg HFOV
  const auto tall = make_camera(c, 168, 294), cropped = make_camera(c, 84, 294, 0.0);
  CHECK(cropped.intrinsics.cy == 0.0);
  CHECK(cropped.intrinsics.fx == tall.intrinsics.fx);
  // A ground point 20 m ahead lies on the same row below the principal point in both: the cropped
  // image is the tall one's lower half.
  const Eigen::Vector3d ahead(20.0 + 1.70, 0.0, 0.0);
  const auto row = [&](const flexmap::geometry::CameraModel& cam) {
    const Eigen::Vector3d p = cam.cam_to_ego.inverse().apply(ahead);
    return cam.intrinsics.fy * p.y() / p.z() + cam.intrinsics.cy;
  };
  CHECK(row(cropped) == Approx(row(tall) - 84.0).margin(1e-9));
  CHECK(row(cropped) == Approx(tall.intrinsics.fy * 1.51 / 20.0).margin(1e-9));
  o.principal_row(0.2);
  Rng rng(3);
  CHECK(make_scene_rig(o, 84, 294, rng)[0].intrinsics.cy == Approx(0.2 * 84));
  CHECK_THROWS_AS(make_camera(c, 84, 294, 1.5), flexmap::Error);
}

TEST_CASE("the AV2-like rig has the seven ring cameras", "[data][synthetic]") {
  SyntheticOptions o;
  o.rig("av2_7");
  const auto cams = rig_cameras(o);
  REQUIRE(cams.size() == 7);
  CHECK(cams[0].name() == "ring_front_center");
  CHECK(cams[0].hfov_deg() < cams[1].hfov_deg());  // the portrait camera is narrower
  for (const auto& c : cams) CHECK(c.name().rfind("ring_", 0) == 0);
}

TEST_CASE("a custom rig comes from the config and the scene rig is jittered", "[data][synthetic]") {
  SyntheticOptions o;
  SyntheticCameraOptions c;
  c.name("left_cam").yaw_deg(90).hfov_deg(90).position({0.0, 0.5, 2.0});
  o.rig("custom").cameras({c}).height_jitter(0.1).pitch_jitter_deg(2.0);
  Rng rng(1);
  const auto rig = make_scene_rig(o, 112, 196, rng);
  REQUIRE(rig.size() == 1);
  CHECK(rig[0].name == "left_cam");
  CHECK(std::abs(flexmap::geometry::view_yaw(rig[0]) - 90 * kDeg) < 1e-9);
  CHECK(std::abs(rig[0].center_ego().z() - 2.0) <= 0.1 + 1e-12);
  // The jittered pitch tilts the optical axis by at most 2 deg.
  const double pitch = std::asin(-rig[0].forward_ego().z()) / kDeg;
  CHECK(std::abs(pitch) <= 2.0 + 1e-9);
  o.rig("nope");
  CHECK_THROWS_AS(rig_cameras(o), flexmap::Error);
}
