// The AV2 reader on the synthetic world written in AV2 layout (av2_writer.h): poses,
// intrinsics, images and GT against the generator's; the dataset factory; the sync of the ring
// cameras to the sweep; the GT cache; problems reported all at once.
#include <cmath>
#include <filesystem>
#include <map>

#include <opencv2/core.hpp>

#include "flexmap/core/error.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "flexmap/io/arrow/arrow_writer.h"
#include "support/av2_test_support.h"
#include "support/catch.h"
#include "support/gt_agreement.h"

using namespace flexmap;
using namespace flexmap::data;
namespace fs = std::filesystem;

TEST_CASE("the AV2 reader reproduces the generator's poses, intrinsics, images and GT", "[data][av2]") {
  const auto world = testing::av2_world_options();
  const auto options = testing::av2_reader_options(world, testing::shared_av2_copy());
  for (const Split split : {Split::kTrain, Split::kVal}) {
    const av2::Av2Dataset reader(options, split, false);
    const synthetic::SyntheticDataset generator(world, split);
    REQUIRE(reader.size() == generator.size());
    REQUIRE(reader.scenes().num_scenes() == generator.scenes().num_scenes());
    CHECK(reader.camera_names() == av2::ring_cameras());
    CHECK(reader.index().dropped_frames == 0);
    double worst_mean = 0;
    testing::Agreement dividers, crossings, boundaries;
    for (int64_t i = 0; i < reader.size(); ++i) {
      SampleRequest request;
      request.num_points = world.gt().eval_num_points();
      request.cameras = generator.camera_names();
      const Sample r = reader.sample(i, request);
      const Sample g = generator.sample(i, request);
      INFO("sample " << i << " " << r.token);
      CHECK(r.timestamp == g.timestamp);
      CHECK(r.frame == g.frame);
      CHECK((r.ego_to_global.translation - g.ego_to_global.translation).norm() < 1e-9);
      CHECK((r.ego_to_global.rotation - g.ego_to_global.rotation).norm() < 1e-9);
      REQUIRE(r.views.size() == g.views.size());
      // Dividers in the ego frame (before the FOV cut, which moves a cut end far along a line
      // that meets the FOV edge at a grazing angle): MapTRv2's chaining and 0.2 m simplification.
      const auto generator_patch =
          geometry::build_patch_elements(generator.scene(g.scene).layers, g.ego_to_global, world.gt().patch_size());
      std::vector<geometry::ViewElement> reader_lines, generator_lines;
      for (const auto& e : reader.gt_cache().elements(i)) reader_lines.push_back({e.cls, e.points, false, -1});
      for (const auto& e : generator_patch) generator_lines.push_back({e.cls, e.points, false, -1});
      testing::class_distance(generator_lines, reader_lines, geometry::kDivider, 0.2, dividers);
      testing::class_distance(reader_lines, generator_lines, geometry::kDivider, 0.2, dividers);
      for (size_t v = 0; v < r.views.size(); ++v) {
        const auto& rv = r.views[v];
        const auto& gv = g.views[v];
        INFO(gv.name);
        testing::check_same_camera(rv, gv);
        worst_mean = std::max(worst_mean, testing::image_difference(rv.image, gv.image).mean);
        // GT before resampling. Crossings: the same rectangles; boundaries: the same surfaces, but
        // their union has sliver gaps (where the synthetic surfaces nearly touch) that flip with the
        // last bits of the pose (read back from a quaternion): measured, not exact.
        const auto reader_pieces = geometry::ego_elements_to_view(reader.gt_cache().elements(i), rv.camera, world.gt());
        const auto generator_pieces = geometry::ego_elements_to_view(generator_patch, gv.camera, world.gt());
        for (auto* pair : {&crossings, &boundaries}) {
          const int cls = pair == &crossings ? geometry::kPedCrossing : geometry::kBoundary;
          testing::class_distance(generator_pieces, reader_pieces, cls, 1e-3, *pair);
          testing::class_distance(reader_pieces, generator_pieces, cls, 1e-3, *pair);
        }
      }
    }
    INFO("dividers: " << dividers.over << " of " << dividers.points << " points beyond 0.2 m, worst " << dividers.worst
                      << "; crossings: " << crossings.over << " of " << crossings.points << " beyond 1e-3 m, worst "
                      << crossings.worst << "; boundaries: " << boundaries.over << " of " << boundaries.points
                      << " beyond 1e-3 m, worst " << boundaries.worst << "; worst mean image difference "
                      << worst_mean);
    CHECK(worst_mean < 5.0);  // of 255; JPEG at 8x the render size (measured 4.3 train, 3.3 val)
    CHECK(dividers.points > 1000);
    CHECK(dividers.over == 0);
    CHECK(crossings.over == 0);
    CHECK(boundaries.over == 0);  // zero-width artefacts removed (docs/gt_pipeline.md); measured 0 of 3,556
    WARN("split " << split_name(split) << ": dividers " << dividers.over << "/" << dividers.points << " > 0.2 m (worst "
                  << dividers.worst << "), crossings " << crossings.over << "/" << crossings.points
                  << " > 1e-3 m, boundaries " << boundaries.over << "/" << boundaries.points << " > 1e-3 m (worst "
                  << boundaries.worst << "), image mean diff " << worst_mean);
  }
}

TEST_CASE("the AV2 reader goes through the dataset factory with data.dataset: av2", "[data][av2]") {
  const auto world = testing::av2_world_options();
  const auto options = testing::av2_reader_options(world, testing::shared_av2_copy());
  const auto d = make_dataset(options, Split::kVal);
  CHECK(d->size() == 4);
  const Sample s = d->sample(1, {{"ring_rear_left", "ring_rear_right"}, 0, false});
  CHECK(s.views.size() == 2);
  CHECK(s.token.find('/') != std::string::npos);
  CHECK_THROWS_WITH(d->sample(0, {{"CAM_FRONT"}, 0, false}), Catch::Contains("not a configured camera"));
}

TEST_CASE("AV2 sync: every camera's nearest image within the tolerance, else the frame is dropped", "[data][av2]") {
  const auto world = testing::av2_world_options();
  const std::string root = testing::fresh_av2_copy("av2_sync");
  auto options = testing::av2_reader_options(world, root);
  // Camera k fires k ms after the sweep: with a 5.5 ms tolerance ring_side_right (6 ms) misses every sweep.
  options.av2().camera_tolerance_ms(5.5);
  {
    const auto index = av2::index_split(options, Split::kVal, 1);
    CHECK(index.samples.empty());
    CHECK(index.dropped_frames == 4);
  }
  options.av2().camera_tolerance_ms(25);
  // One image of one val frame removed: that frame is dropped and counted, the others stay.
  const auto val = av2::index_split(options, Split::kVal, 1);
  REQUIRE(val.samples.size() == 4);
  const auto& f = val.samples[2].cameras[3];
  const std::string image =
      val.log_dirs[0] + "/sensors/cameras/ring_rear_left/" + std::to_string(f.timestamp_ns) + ".jpg";
  REQUIRE(fs::remove(image));
  const auto after = av2::index_split(options, Split::kVal, 1);
  CHECK(after.samples.size() == 3);
  CHECK(after.dropped_frames == 1);
  CHECK(after.candidate_frames == 4);
  // Every 2nd sweep.
  options.av2().val_interval(2);
  CHECK(av2::index_split(options, Split::kVal, 1).candidate_frames == 2);
  // Each camera's extrinsic goes through the ego pose at its own image's timestamp: the ego moved
  // by d (city frame) at camera k's images moves that camera by R_ref^T d in the sample's frame.
  const std::string pose_file = val.log_dirs[0] + "/city_SE3_egovehicle.feather";
  const io::arrow::Table poses = io::arrow::read_arrow_file(pose_file);
  std::map<int64_t, Eigen::Vector3d> shift;  // image timestamp -> d
  for (const auto& s : val.samples) {
    for (size_t c = 1; c < s.cameras.size(); ++c) {
      shift[s.cameras[c].timestamp_ns] =
          Eigen::Vector3d(0.1 * static_cast<double>(c), -0.05 * static_cast<double>(c), 0.02);
    }
  }
  const auto t = poses.integers("timestamp_ns");
  std::vector<double> xyz[3] = {poses.numbers("tx_m"), poses.numbers("ty_m"), poses.numbers("tz_m")};
  for (size_t r = 0; r < t.size(); ++r) {
    const auto it = shift.find(t[r]);
    for (int k = 0; k < 3 && it != shift.end(); ++k) xyz[k][r] += it->second[k];
  }
  io::arrow::Table moved;
  for (const auto& c : poses.columns()) {
    const int k = c.name() == "tx_m" ? 0 : c.name() == "ty_m" ? 1 : c.name() == "tz_m" ? 2 : -1;
    moved.add(k < 0 ? c : io::arrow::Column::floats(c.name(), io::arrow::ColumnType::kFloat64, xyz[k]));
  }
  io::arrow::write_arrow_file(pose_file, moved);
  options.av2().val_interval(1);
  const auto after_move = av2::index_split(options, Split::kVal, 1);
  REQUIRE(after_move.samples.size() == 3);
  for (size_t i = 0; i < 3; ++i) {
    const auto& a = after.samples[i];
    const auto& b = after_move.samples[i];
    CHECK((b.reference_to_city.translation - a.reference_to_city.translation).norm() < 1e-12);  // the sweep's pose
    for (size_t c = 0; c < a.cameras.size(); ++c) {
      INFO("sample " << i << " camera " << c);
      const auto it = shift.find(a.cameras[c].timestamp_ns);
      const Eigen::Vector3d d = c == 0 || it == shift.end() ? Eigen::Vector3d::Zero() : it->second;
      CHECK((c == 0 || it != shift.end()));
      const Eigen::Vector3d expected =
          a.cameras[c].cam_to_reference.translation + a.reference_to_city.rotation.transpose() * d;
      CHECK((b.cameras[c].cam_to_reference.translation - expected).norm() < 1e-9);
      CHECK((b.cameras[c].cam_to_reference.rotation - a.cameras[c].cam_to_reference.rotation).norm() < 1e-12);
      CHECK((b.cameras[c].ego_to_city.translation - a.cameras[c].ego_to_city.translation - d).norm() < 1e-9);
    }
  }
  fs::remove_all(root);
}

TEST_CASE("AV2 problems are listed together and name the log and the file", "[data][av2]") {
  const auto world = testing::av2_world_options();
  const std::string root = testing::fresh_av2_copy("av2_problems");
  const auto options = testing::av2_reader_options(world, root);
  const auto train = av2::index_split(options, Split::kTrain, 1);
  REQUIRE(train.log_dirs.size() == 2);
  fs::remove(train.log_dirs[0] + "/calibration/intrinsics.feather");
  fs::remove(train.log_dirs[1] + "/city_SE3_egovehicle.feather");
  const auto broken = av2::index_split(options, Split::kTrain, 2);
  REQUIRE(broken.problems.size() == 2);
  CHECK(broken.problems[0].str().find("intrinsics.feather") != std::string::npos);
  CHECK(broken.problems[1].str().find("city_SE3_egovehicle.feather") != std::string::npos);
  CHECK_THROWS_WITH(
      av2::Av2Dataset(options, Split::kTrain, false),
      Catch::Contains("Argoverse 2 train: 2 problem(s) in the logs") && Catch::Contains("intrinsics.feather"));
  // The excluded-log list leaves a log out of its split.
  auto excluding = options;
  const std::string list = root + "/excluded.json";
  std::ofstream(list) << "{\"map_changes\": [\"" << train.log_ids[1] << "\"]}";
  excluding.av2().excluded_logs_file(list);
  const auto fewer = av2::index_split(excluding, Split::kTrain, 1);
  CHECK(fewer.excluded_logs == std::vector<std::string>{train.log_ids[1]});
  CHECK(fewer.problems.size() == 1);  // only the first log's missing intrinsics
  fs::remove_all(root);
}
