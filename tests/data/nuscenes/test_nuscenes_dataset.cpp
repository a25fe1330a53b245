// The nuScenes reader on the synthetic world written in nuScenes format: poses, intrinsics,
// images and GT equal the generator's; the LIDAR_TOP reference frame; the per-camera ego pose;
// the GT cache's reuse and rebuild.
#include <filesystem>

#include <opencv2/core.hpp>

#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "support/catch.h"
#include "support/gt_agreement.h"
#include "support/nuscenes_test_support.h"

using namespace flexmap;
using namespace flexmap::data;
namespace fs = std::filesystem;

namespace {

// One copy at the real image size for the whole binary.
const std::string& full_size_copy() {
  static const std::string root = testing::write_nuscenes_copy("nuscenes_dataset", testing::nuscenes_world_options());
  return root;
}

// The same geometry: per class, the vertices of one side's pieces against the other side's pieces
// (before resampling, so that no chord error enters), both ways. A boundary that grazes the edge
// of bev_range or of the FOV can be cut into a fragment shorter than min_piece_length (then
// dropped) on one side only, since the road_segment + lane union has extra collinear vertices that
// the road surfaces alone do not have: those fragments are the only points allowed beyond `tol`.
void check_same_geometry(const std::vector<geometry::ViewElement>& a, const std::vector<geometry::ViewElement>& b,
                         double tol, testing::Agreement& agreement) {
  for (int cls = 0; cls < geometry::kNumClasses; ++cls) {
    testing::class_distance(a, b, cls, tol, agreement);
    testing::class_distance(b, a, cls, tol, agreement);
  }
}

// Whether the resampled element lists match one to one within `tol` m (the same pieces). A
// boundary that touches the range edge may be cut into two pieces on one side only: the
// road_segment + lane union has other (coincident) vertices than the road surfaces alone.
bool same_pieces(const std::vector<geometry::ViewElement>& a, const std::vector<geometry::ViewElement>& b, double tol) {
  if (a.size() != b.size()) return false;
  std::vector<bool> used(b.size(), false);
  for (const auto& e : a) {
    bool found = false;
    for (size_t j = 0; j < b.size() && !found; ++j) {
      if (!used[j] && b[j].cls == e.cls && b[j].closed == e.closed &&
          testing::polyline_distance(e.points, b[j].points) <= tol) {
        used[j] = found = true;
      }
    }
    if (!found) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("the nuScenes reader reproduces the generator's poses, intrinsics, images and GT", "[data][nuscenes]") {
  const auto world = testing::nuscenes_world_options();
  const auto options = testing::nuscenes_reader_options(world, full_size_copy());
  for (const Split split : {Split::kTrain, Split::kVal}) {
    const nuscenes::NuscenesDataset reader(options, split, false);
    const synthetic::SyntheticDataset generator(world, split);
    REQUIRE(reader.size() == generator.size());
    REQUIRE(reader.scenes().num_scenes() == generator.scenes().num_scenes());
    CHECK(reader.camera_names() == generator.camera_names());
    double worst_image = 0, worst_mean = 0;
    int views = 0, same = 0;
    testing::Agreement agreement;
    for (int64_t i = 0; i < reader.size(); ++i) {
      SampleRequest request;
      request.num_points = world.gt().eval_num_points();
      const Sample r = reader.sample(i, request);
      const Sample g = generator.sample(i, request);
      INFO("sample " << i << " " << g.token);
      CHECK(r.token == synthetic::nuscenes_token("sample/" + g.token));
      CHECK(r.timestamp == g.timestamp);
      CHECK(r.frame == g.frame);
      CHECK((r.ego_to_global.translation - g.ego_to_global.translation).norm() < 1e-9);
      CHECK((r.ego_to_global.rotation - g.ego_to_global.rotation).norm() < 1e-9);
      REQUIRE(r.views.size() == g.views.size());
      for (size_t v = 0; v < r.views.size(); ++v) {
        const auto& rv = r.views[v];
        const auto& gv = g.views[v];
        INFO(gv.name);
        testing::check_same_camera(rv, gv);
        // Images: upscaled to 1600 x 900, JPEG at quality 92, decoded at 1/4 and area-averaged back.
        const auto d = testing::image_difference(rv.image, gv.image);
        worst_mean = std::max(worst_mean, d.mean);
        worst_image = std::max(worst_image, d.max);
        views += 1;
        same += same_pieces(gv.gt, rv.gt, 1e-3) ? 1 : 0;
        // The pieces before resampling: the reader's from its GT cache, the generator's from its layers.
        const auto reader_pieces = geometry::ego_elements_to_view(reader.gt_cache().elements(i), rv.camera, world.gt());
        const auto generator_pieces = geometry::ego_elements_to_view(
            geometry::build_patch_elements(generator.scene(g.scene).layers, g.ego_to_global, world.gt().patch_size()),
            gv.camera, world.gt());
        check_same_geometry(generator_pieces, reader_pieces, 1e-3, agreement);
      }
    }
    INFO("worst mean abs difference " << worst_mean << ", worst pixel " << worst_image
                                      << "; views with the same pieces " << same << " of " << views);
    CHECK(worst_mean < 4.0);  // of 255 (measured: docs/experiments/dataset_speed.md)
    // The road_segment + lane unions of the copy against the road surfaces alone: the same GT once
    // the seams' zero-width artefacts are gone (measured: 36 of 36 and 18 of 18 views, worst 1.5e-13 m).
    CHECK(same == views);
    CHECK(agreement.over == 0);
    CHECK(agreement.worst < 1e-9);
    WARN("split " << split_name(split) << ": " << agreement.over << " of " << agreement.points
                  << " GT vertices farther than 1e-3 m from the other side's, worst " << agreement.worst << " m");
    WARN("split " << split_name(split) << ": worst mean abs image difference " << worst_mean << ", worst pixel "
                  << worst_image << "; " << same << " of " << views << " views with the same pieces");
  }
}

TEST_CASE("the nuScenes reader goes through the dataset factory with data.dataset: nuscenes", "[data][nuscenes]") {
  const auto options = testing::nuscenes_reader_options(testing::nuscenes_world_options(), full_size_copy());
  const auto dataset = make_dataset(options, Split::kVal);
  CHECK(dataset->size() == 3);
  CHECK(dataset->options().dataset() == "nuscenes");
  SampleRequest r;
  r.cameras = {"CAM_BACK", "CAM_FRONT"};
  r.with_images = false;
  const Sample s = dataset->sample(2, r);
  REQUIRE(s.views.size() == 2);
  CHECK(s.views[0].name == "CAM_BACK");
  CHECK(s.views[0].image.empty());
  r.cameras = {"CAM_NOPE"};
  CHECK_THROWS_WITH(dataset->sample(0, r), Catch::Contains("CAM_NOPE") && Catch::Contains(dataset->token(0)));
}

TEST_CASE("the sample's ego frame is MapTR's patch frame at LIDAR_TOP, camera extrinsics go through their own ego pose",
          "[data][nuscenes]") {
  const auto world = testing::nuscenes_world_options();
  const std::string root = testing::write_nuscenes_copy("nuscenes_frames", world, 392, 224);
  const auto options = testing::nuscenes_reader_options(world, root);
  const std::string tables = root + "/v1.0-synthetic/";
  SampleRequest request;
  request.with_images = false;
  const Sample before = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(1, request);

  // The written ego pose is the vehicle's: the reference lies kLidarTranslation x, y ahead of it,
  // turned by the LiDAR's yaw error.
  auto poses = testing::read_json_file(tables + "ego_pose.json");
  auto sd = testing::read_json_file(tables + "sample_data.json");
  auto calib = testing::read_json_file(tables + "calibrated_sensor.json");
  std::string lidar_calib, lidar_pose, front_pose;
  for (const auto& c : calib) {
    if (c["sensor_token"] == synthetic::nuscenes_token("sensor/LIDAR_TOP")) lidar_calib = c["token"];
  }
  REQUIRE(!lidar_calib.empty());
  for (const auto& r : sd) {
    if (r["sample_token"] != before.token) continue;
    if (r["calibrated_sensor_token"] == lidar_calib) lidar_pose = r["ego_pose_token"];
    if (std::string(r["filename"]).find("/CAM_FRONT/") != std::string::npos) front_pose = r["ego_pose_token"];
  }
  REQUIRE(!lidar_pose.empty());
  REQUIRE(!front_pose.empty());
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();  // the vehicle's x axis, global frame
  for (const auto& p : poses) {
    if (p["token"] != lidar_pose) continue;
    const auto vehicle = geometry::Rigid3::from_lists(p["rotation"], p["translation"]);
    const Eigen::Vector3d ahead =
        vehicle.rotation * Eigen::Vector3d(synthetic::kLidarTranslation[0], synthetic::kLidarTranslation[1], 0);
    CHECK((vehicle.translation + ahead - before.ego_to_global.translation).norm() < 1e-9);
    forward = vehicle.rotation.col(0);
    const double yaw_error = geometry::wrap_angle(before.ego_to_global.yaw() - vehicle.yaw());
    CHECK(yaw_error * 180 / M_PI == Approx(0.1165).margin(1e-4));
  }
  REQUIRE(forward.norm() > 0.5);

  SECTION("moving LIDAR_TOP 1 m forward on the car moves the reference frame and the GT 1 m") {
    const auto old_patch = nuscenes::NuscenesDataset(options, Split::kVal, false).gt_cache().elements(1);
    for (auto& c : calib) {
      if (c["token"] == lidar_calib) c["translation"][0] = c["translation"][0].get<double>() + 1.0;
    }
    testing::write_json_file(tables + "calibrated_sensor.json", calib);
    const Sample after = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(1, request);
    CHECK((after.ego_to_global.translation - before.ego_to_global.translation - forward).norm() < 1e-9);
    // The camera moved 1 m back relative to the reference (along the car's x, seen from the reference).
    const Eigen::Vector3d shift = before.ego_to_global.rotation.transpose() * forward;
    REQUIRE(before.views[0].name == "CAM_FRONT");
    CHECK(
        (after.views[0].camera.cam_to_ego.translation - before.views[0].camera.cam_to_ego.translation + shift).norm() <
        1e-9);
    // The same map, 1 m further back in the new frame: every vertex of the old patch elements
    // (away from the patch edge, where the cut moves) lies on a new one of its class, 1 m back.
    const auto new_patch = nuscenes::NuscenesDataset(options, Split::kVal, false).gt_cache().elements(1);
    size_t checked = 0;
    for (const auto& e : old_patch) {
      for (const auto& p : e.points) {
        const Eigen::Vector2d q = p - shift.head<2>();
        if (q.cwiseAbs().maxCoeff() > 55) continue;
        double best = 1e9;
        for (const auto& f : new_patch) {
          if (f.cls == e.cls) best = std::min(best, testing::directed_distance({q}, f.points));
        }
        CHECK(best < 1e-6);
        ++checked;
      }
    }
    CHECK(checked > 20);
  }
  SECTION("a camera's own ego pose enters its extrinsic into the sample's frame") {
    for (auto& p : poses) {
      if (p["token"] == front_pose) p["translation"][0] = p["translation"][0].get<double>() + 2.0;
    }
    // CAM_FRONT's ego pose is its own row: give it a different token shared by nothing else.
    testing::write_json_file(tables + "ego_pose.json", poses);
    const Sample after = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(1, request);
    const Eigen::Vector3d expected = before.ego_to_global.rotation.transpose() * Eigen::Vector3d(2, 0, 0);
    CHECK((after.views[0].camera.cam_to_ego.translation - before.views[0].camera.cam_to_ego.translation - expected)
              .norm() < 1e-9);
    CHECK((after.views[0].ego_to_global.translation - before.views[0].ego_to_global.translation -
           Eigen::Vector3d(2, 0, 0))
              .norm() < 1e-9);
    // The other cameras and the reference are unchanged.
    CHECK((after.ego_to_global.translation - before.ego_to_global.translation).norm() < 1e-12);
    CHECK((after.views[3].camera.cam_to_ego.translation - before.views[3].camera.cam_to_ego.translation).norm() <
          1e-12);
  }
  fs::remove_all(root);
}

TEST_CASE("the GT cache is reused while its stamp matches and rebuilt when it is stale or corrupt",
          "[data][nuscenes]") {
  const auto world = testing::nuscenes_world_options();
  const std::string root = testing::write_nuscenes_copy("nuscenes_cache", world, 392, 224);
  auto options = testing::nuscenes_reader_options(world, root);
  const std::string cache = root + "/cache/gt_val.bin";
  SampleRequest request;
  request.with_images = false;
  const Sample first = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(2, request);
  REQUIRE(fs::is_regular_file(cache));
  const auto built = fs::last_write_time(cache);
  {
    // Reused: the file is not written again, the GT is the same.
    const Sample again = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(2, request);
    CHECK(fs::last_write_time(cache) == built);
    REQUIRE(again.views[0].gt.size() == first.views[0].gt.size());
  }
  SECTION("another patch size makes it stale") {
    options.gt().patch_size(100.0);
    nuscenes::NuscenesDataset d(options, Split::kVal, false);
    CHECK(fs::last_write_time(cache) != built);
  }
  SECTION("a flipped byte makes it corrupt") {
    std::string bytes;
    {
      std::ifstream in(cache, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 0x10;
    std::ofstream(cache, std::ios::binary | std::ios::trunc) << bytes;
    const auto corrupted = fs::last_write_time(cache);
    const Sample rebuilt = nuscenes::NuscenesDataset(options, Split::kVal, false).sample(2, request);
    CHECK(fs::last_write_time(cache) != corrupted);
    CHECK(rebuilt.views[0].gt.size() == first.views[0].gt.size());
  }
  fs::remove_all(root);
}
