#include <chrono>

#include <opencv2/core.hpp>

#include "flexmap/core/error.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "support/catch.h"
#include "support/synthetic_test_support.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;

namespace {

bool same_gt(const std::vector<flexmap::geometry::ViewElement>& a,
             const std::vector<flexmap::geometry::ViewElement>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].cls != b[i].cls || a[i].points.size() != b[i].points.size()) return false;
    for (size_t k = 0; k < a[i].points.size(); ++k) {
      if (a[i].points[k] != b[i].points[k]) return false;
    }
  }
  return true;
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

}  // namespace

TEST_CASE("synthetic samples are deterministic by seed and index and independent of call order", "[data][synthetic]") {
  const auto o = flexmap::testing::small_synthetic_options(7);
  const SyntheticDataset a(o, Split::kTrain), b(o, Split::kTrain);
  REQUIRE(a.size() == 20);
  REQUIRE(a.num_scenes() == 4);
  const auto s3_first = a.sample(3);
  a.sample(12);  // another scene in between
  const auto s3_again = a.sample(3);
  const auto s3_other = b.sample(3);
  REQUIRE(s3_first.views.size() == 6);
  CHECK(s3_first.token == "synth-7-3");
  for (size_t v = 0; v < 6; ++v) {
    CHECK(same_image(s3_first.views[v].image, s3_again.views[v].image));
    CHECK(same_image(s3_first.views[v].image, s3_other.views[v].image));
    CHECK(same_gt(s3_first.views[v].gt, s3_other.views[v].gt));
  }
  CHECK((s3_first.ego_to_global.translation - s3_other.ego_to_global.translation).norm() == 0);

  // Another seed, or the val split, gives another world.
  const SyntheticDataset c(flexmap::testing::small_synthetic_options(8), Split::kTrain), val(o, Split::kVal);
  const auto s3_c = c.sample(3), s3_val = val.sample(3);
  CHECK_FALSE(same_image(s3_first.views[0].image, s3_c.views[0].image));
  CHECK_FALSE(same_image(s3_first.views[0].image, s3_val.views[0].image));
  CHECK(s3_val.token == "synth-7-val-3");
}

TEST_CASE("consecutive indices are consecutive frames of one drive", "[data][synthetic]") {
  const auto o = flexmap::testing::small_synthetic_options(3);
  const SyntheticDataset ds(o, Split::kTrain);
  const auto& so = o.synthetic();
  for (int64_t scene = 0; scene < ds.num_scenes(); ++scene) {
    for (int64_t f = 0; f + 1 < ds.frames_per_scene(); ++f) {
      const int64_t i = scene * ds.frames_per_scene() + f;
      const auto a = ds.sample(i, {{"CAM_FRONT"}, 0, false}), b = ds.sample(i + 1, {{"CAM_FRONT"}, 0, false});
      CHECK(a.scene == scene);
      CHECK(b.scene == scene);
      CHECK(b.frame == a.frame + 1);
      CHECK(b.timestamp - a.timestamp == static_cast<int64_t>(so.frame_interval() * 1e6));
      // The ego moves forward by speed * dt (plus a little lateral wobble).
      const Eigen::Vector3d step = b.ego_to_global.translation - a.ego_to_global.translation;
      const double dt = so.frame_interval();
      CHECK(step.norm() >= so.speed()[0] * dt * 0.95);
      CHECK(step.norm() <= so.speed()[1] * dt * 1.05);
      CHECK(step.head<2>().dot(a.ego_to_global.rotation.col(0).head<2>()) > 0);
      CHECK(a.ego_to_global.translation.z() == 0);
    }
  }
}

TEST_CASE("every view has the GT pipeline's targets and an RGB image of the configured size", "[data][synthetic]") {
  auto o = flexmap::testing::small_synthetic_options(11);
  const SyntheticDataset ds(o, Split::kTrain);
  int dividers = 0, boundaries = 0;
  for (int64_t i = 0; i < ds.size(); i += 3) {
    const auto s = ds.sample(i, {{"CAM_FRONT", "CAM_BACK"}});
    REQUIRE(s.views.size() == 2);
    CHECK(s.views[0].name == "CAM_FRONT");
    CHECK(s.views[1].name == "CAM_BACK");
    for (const auto& v : s.views) {
      CHECK(v.image.type() == CV_8UC3);
      CHECK(v.image.rows == 112);
      CHECK(v.image.cols == 196);
      for (const auto& e : v.gt) {
        CHECK(e.points.size() == 20);
        dividers += e.cls == flexmap::geometry::kDivider;
        boundaries += e.cls == flexmap::geometry::kBoundary;
        for (const auto& p : e.points) {
          CHECK(std::abs(p.x()) <= 30.0 + 1e-6);
          CHECK(std::abs(p.y()) <= 30.0 + 1e-6);
        }
      }
      // The lower image rows are ground (darker than the sky at the top, on average not saturated).
      const cv::Scalar top = cv::mean(v.image.rowRange(0, 10)), bottom = cv::mean(v.image.rowRange(100, 112));
      CHECK(top[2] > bottom[2]);  // blue sky vs grey ground
    }
  }
  // The ego drives on a road: both cameras see dividers and kerbs in every sample.
  CHECK(dividers >= 2 * 7);
  CHECK(boundaries >= 2 * 7);
  const auto eval = ds.sample(0, {{"CAM_FRONT"}, 100, false});
  for (const auto& e : eval.views[0].gt) CHECK(e.points.size() == 100);
  CHECK(eval.views[0].image.empty());
  CHECK_THROWS_AS(ds.sample(20), flexmap::Error);
  CHECK_THROWS_AS(ds.sample(0, {{"CAM_NOPE"}}), flexmap::Error);
}
