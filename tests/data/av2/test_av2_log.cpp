// The AV2 log readers on the real fixture log (tests/fixtures/av2): calibration by sensor name,
// the rig's layout from the quaternions, pose lookup and interpolation, the map archive, and
// MapTRv2-style GT at a few timestamps drawn to PNG.
#include <cmath>
#include <filesystem>
#include <set>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_map_gt.h"
#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/av2/log_views.h"
#include "flexmap/data/av2/map_archive.h"
#include "flexmap/data/synthetic/sample_drawing.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::data::av2;

namespace {

std::string fixture_log() { return testing::fixture_dir() + "/av2/val/7fab2350-7eaf-3b7e-a39d-6937a4c1bede"; }

std::string map_file() {
  return fixture_log() + "/map/log_map_archive_7fab2350-7eaf-3b7e-a39d-6937a4c1bede____PIT_city_47896.json";
}

double deg(double rad) { return rad * 180.0 / M_PI; }

}  // namespace

TEST_CASE("AV2 calibration: rows by sensor name, the ring's layout from the quaternions", "[data][av2]") {
  const Calibration c = Calibration::load(fixture_log());
  CHECK(c.intrinsics.size() == 9);
  CHECK(c.sensor_to_ego.size() == 11);
  const auto front = c.camera("ring_front_center");
  CHECK(front.intrinsics.fx == Approx(1776.04).margin(0.005));
  CHECK(front.intrinsics.cx == Approx(777.99).margin(0.005));
  CHECK(front.intrinsics.width == 1550);
  CHECK(front.intrinsics.height == 2048);
  CHECK(c.camera("ring_front_left").intrinsics.fx == Approx(1687.53).margin(0.005));
  // Where each optical axis points (yaw of camera +z in the ego frame, deg) and that camera +y
  // (image down) is the ego's down: the (w, x, y, z) order and sensor -> ego direction are right.
  const std::vector<std::pair<std::string, double>> layout = {
      {"ring_front_center", 0}, {"ring_front_left", 45}, {"ring_front_right", -45}, {"ring_side_left", 99},
      {"ring_side_right", -99}, {"ring_rear_left", 153}, {"ring_rear_right", -153}};
  for (const auto& [name, yaw] : layout) {
    INFO(name);
    const auto cam = c.camera(name);
    const Eigen::Vector3d f = cam.forward_ego();
    CHECK(deg(std::atan2(f.y(), f.x())) == Approx(yaw).margin(8));
    CHECK(std::abs(f.z()) < 0.1);  // about level
    CHECK(cam.cam_to_ego.rotate(Eigen::Vector3d::UnitY()).z() < -0.99);
    CHECK(cam.center_ego().z() == Approx(1.4).margin(0.2));  // mounted ~1.4 m above the ego origin
  }
  CHECK_THROWS_WITH(c.camera("ring_roof"), Catch::Contains("intrinsics.feather: no intrinsics for camera ring_roof"));
  CHECK_THROWS_WITH(Calibration::load("/nonexistent/log"),
                    Catch::Contains("/nonexistent/log/calibration/intrinsics.feather"));
}

TEST_CASE("AV2 poses: exact, interpolated, out of tolerance", "[data][av2]") {
  const io::arrow::Table table = io::arrow::read_arrow_file(fixture_log() + "/city_SE3_egovehicle.feather");
  const PoseTrack track = PoseTrack::from_table(table);
  REQUIRE(track.timestamps().size() == 2706);
  const auto& ts = track.timestamps();
  // Exact: the row itself.
  const auto t = table.integers("timestamp_ns");
  const size_t row = 1000;
  const auto exact = track.at(t[row], 0);
  CHECK(exact.translation.x() == table.numbers("tx_m")[row]);
  CHECK(Eigen::Quaterniond(exact.rotation).w() == Approx(std::abs(table.numbers("qw")[row])).margin(1e-12));
  // Between two poses 10 ms apart: the translation's midpoint and the rotation halfway (slerp).
  size_t i = 0;
  while (ts[i + 1] - ts[i] < 9000000) ++i;
  const int64_t mid = ts[i] + (ts[i + 1] - ts[i]) / 2;
  const auto a = track.at(ts[i], 0), b = track.at(ts[i + 1], 0), m = track.at(mid, 10000000);
  const double w = static_cast<double>(mid - ts[i]) / static_cast<double>(ts[i + 1] - ts[i]);
  CHECK((m.translation - ((1 - w) * a.translation + w * b.translation)).norm() < 1e-9);
  const double ab = Eigen::AngleAxisd(a.rotation.transpose() * b.rotation).angle();
  const double am = Eigen::AngleAxisd(a.rotation.transpose() * m.rotation).angle();
  CHECK(ab > 0);
  CHECK(am == Approx(w * ab).margin(1e-12));
  // Out of tolerance: an error naming the file and both timestamps.
  CHECK_THROWS_WITH(track.at(mid, 1000), Catch::Contains("city_SE3_egovehicle.feather") &&
                                             Catch::Contains(std::to_string(mid) + " ns") &&
                                             Catch::Contains("the nearest is at"));
  CHECK_THROWS_WITH(track.at(ts.back() + 20000000, 10000000), Catch::Contains("no pose within"));
  CHECK(track.at(ts.back() + 5000000, 10000000).translation == track.at(ts.back(), 0).translation);
}

TEST_CASE("the AV2 map archive: lanes, crossings and drivable areas in file order", "[data][av2]") {
  const Av2Map map = Av2Map::load(map_file());
  CHECK(map.lanes.size() == 183);
  CHECK(map.crossings.size() == 11);
  CHECK(map.areas.size() == 13);
  const LaneSegment* l = map.lane(38109167);
  REQUIRE(l != nullptr);
  CHECK(l->is_intersection);
  CHECK(l->left_neighbor == std::optional<int64_t>(38109519));
  CHECK_FALSE(l->right_neighbor);
  CHECK(l->successors == std::vector<int64_t>{38109400});
  CHECK(l->predecessors == std::vector<int64_t>{38117100});
  CHECK(l->left.size() == 2);
  CHECK(l->left[0].z() == Approx(70.51));
  CHECK(map.crossings[0].id == 2356431);
  CHECK(map.crossings[0].edge1[0].x() == Approx(5236.97));
  CHECK(map.areas[0].id == 1225617);
  CHECK_THROWS_WITH(Av2Map::parse("{\"lane_segments\": {\"1\": {\"id\": 1}}}", "m.json"),
                    Catch::Contains("m.json: lane_segments/1: no member 'is_intersection'"));
  CHECK_THROWS_WITH(Av2Map::parse("{\"lane_segments\": [", "m.json"), Catch::Contains("m.json: malformed JSON"));
}

TEST_CASE("AV2 GT of the fixture log at several timestamps, drawn", "[data][av2]") {
  const Av2Map map = Av2Map::load(map_file());
  const PoseTrack track =
      PoseTrack::from_table(io::arrow::read_arrow_file(fixture_log() + "/city_SE3_egovehicle.feather"));
  const Calibration calib = Calibration::load(fixture_log());
  geometry::GtOptions gt;
  const std::string out_dir = testing::temp_dir("av2_gt");
  const auto& ts = track.timestamps();
  std::set<int> classes_seen;
  for (const size_t k : {size_t{0}, ts.size() / 3, 2 * ts.size() / 3, ts.size() - 1}) {
    INFO("pose " << k);
    const auto pose = track.at(ts[k], 0);
    const Av2Layers layers = extract_av2_layers(map, pose, gt.patch_size());
    CHECK(layers.invalid_lanes < 3);
    CHECK(!layers.layers.dividers.empty());
    CHECK(!layers.layers.road_surfaces.empty());
    const auto elements = geometry::build_patch_elements(layers.layers, geometry::Rigid3::identity(), gt.patch_size());
    const data::Sample sample = ring_gt_sample(elements, calib, gt, 0.25, "7fab2350/" + std::to_string(ts[k]));
    int64_t in_views = 0;
    for (const auto& view : sample.views) {
      for (const auto& e : view.gt) {
        classes_seen.insert(e.cls);
        for (const auto& p : e.points) {
          CHECK(p.x() >= gt.bev_range()[0] - 1e-6);
          CHECK(p.y() <= gt.bev_range()[3] + 1e-6);
        }
      }
      in_views += static_cast<int64_t>(view.gt.size());
    }
    CHECK(in_views > 10);
    const cv::Mat picture = data::synthetic::draw_sample(sample, gt, 200);
    const std::string png = out_dir + "/gt_" + std::to_string(k) + ".png";
    REQUIRE(cv::imwrite(png, picture));
    CHECK(std::filesystem::file_size(png) > 10000);
  }
  // The log drives past crossings: every class appears somewhere.
  CHECK(classes_seen == std::set<int>{0, 1, 2});
  if (!std::getenv("FLEXMAP_KEEP_PICTURES")) std::filesystem::remove_all(out_dir);
}
