#include <torch/torch.h>

#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/inference/image_tensor.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/losses.h"
#include "flexmap/training/pv_seg_targets.h"
#include "support/catch.h"
#include "support/train_test_support.h"

using flexmap::geometry::CameraModel;
using flexmap::geometry::ViewElement;
using namespace flexmap::training;

namespace {

// A level front camera 1.5 m above the ego origin, 196 x 112 px, f = 100 px, centred principal
// point. Camera (x right, y down, z forward) -> ego (x forward, y left, z up).
CameraModel front_camera() {
  CameraModel c;
  c.name = "CAM_FRONT";
  c.intrinsics.fx = c.intrinsics.fy = 100;
  c.intrinsics.cx = 98;
  c.intrinsics.cy = 56;
  c.intrinsics.width = 196;
  c.intrinsics.height = 112;
  c.cam_to_ego.rotation << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  c.cam_to_ego.translation = {0, 0, 1.5};
  return c;
}

ViewElement line(int cls, double x, double y0, double y1) {
  ViewElement e;
  e.cls = cls;
  e.points = {{x, y0}, {x, y1}};
  return e;
}

}  // namespace

TEST_CASE("pv_seg_mask draws each element where the camera sees it", "[training][pv_seg]") {
  const auto cam = front_camera();
  // Straight ahead (view x = 0) from 5 to 25 m: image column u = 98 (grid 28 wide: cell 13.5),
  // rows v = 56 + 150 / d, from 86 (d = 5) to 62 (d = 25); on the 16-row grid 12.3 .. 8.9.
  const auto m = pv_seg_mask({line(2, 0.0, 5.0, 25.0)}, cam, 16, 28, 3, 1, "test");
  REQUIRE(m.sizes().vec() == std::vector<int64_t>{3, 16, 28});
  CHECK(m[0].sum().item<double>() == 0);
  CHECK(m[1].sum().item<double>() == 0);
  const auto on = m[2].nonzero();  // [K, 2] (row, col)
  REQUIRE(on.size(0) >= 4);
  CHECK(on.select(1, 0).min().item<int64_t>() >= 8);
  CHECK(on.select(1, 0).max().item<int64_t>() <= 12);
  CHECK(on.select(1, 1).min().item<int64_t>() >= 13);
  CHECK(on.select(1, 1).max().item<int64_t>() <= 14);
  CHECK(m.max().item<double>() == 1.0);
  // Thickness widens it; one class-agnostic channel takes every class.
  CHECK(pv_seg_mask({line(2, 0.0, 5.0, 25.0)}, cam, 16, 28, 3, 3, "test").sum().item<double>() >
        m.sum().item<double>());
  const auto agnostic = pv_seg_mask({line(0, -3.0, 5.0, 25.0), line(1, 3.0, 5.0, 25.0)}, cam, 16, 28, 1, 1, "test");
  CHECK(agnostic.size(0) == 1);
  CHECK(agnostic.sum().item<double>() > 0);
  // A line to the right (view x = +3) lands in columns right of the centre.
  const auto right = pv_seg_mask({line(0, 3.0, 5.0, 25.0)}, cam, 16, 28, 3, 1, "test")[0].nonzero();
  REQUIRE(right.size(0) > 0);
  CHECK(right.select(1, 1).min().item<int64_t>() >= 14);
}

TEST_CASE("pv_seg_mask leaves out what is behind the camera and rejects unknown classes", "[training][pv_seg]") {
  const auto cam = front_camera();
  CHECK(pv_seg_mask({line(0, 0.0, -25.0, -5.0)}, cam, 16, 28, 3, 1, "test").sum().item<double>() == 0);
  // A line from behind to ahead is drawn only for its part in front of the camera.
  const auto through = pv_seg_mask({line(0, 0.0, -10.0, 25.0)}, cam, 16, 28, 3, 1, "test");
  CHECK(through.sum().item<double>() > 0);
  CHECK(pv_seg_mask({}, cam, 16, 28, 3, 1, "test").sum().item<double>() == 0);
  CHECK_THROWS_WITH(pv_seg_mask({line(3, 0.0, 5.0, 25.0)}, cam, 16, 28, 3, 1, "tok/CAM_FRONT"),
                    Catch::Contains("tok/CAM_FRONT") && Catch::Contains("class 3"));
}

TEST_CASE("pv_seg_loss is the mean BCE with pos_weight", "[training][pv_seg][losses]") {
  const auto x = torch::tensor({0.5, -1.0, 2.0, 0.0}, torch::kFloat32).view({1, 1, 1, 2, 2});
  const auto t = torch::tensor({1.0, 0.0, 0.0, 1.0}, torch::kFloat32).view({1, 1, 1, 2, 2});
  auto sp = [](double z) { return std::log1p(std::exp(z)); };  // softplus: -log sigmoid(-z)
  // pos_weight 2: positives 2 * -log(sigmoid(x)) = 2 softplus(-x); negatives softplus(x).
  const double expected = (2 * sp(-0.5) + sp(-1.0) + sp(2.0) + 2 * sp(0.0)) / 4;
  CHECK(pv_seg_loss(x, t, 2.0).item<double>() == Approx(expected).epsilon(1e-6));
  CHECK_THROWS_WITH(pv_seg_loss(x, t.view({1, 1, 4, 1, 1}), 1.0), Catch::Contains("differ"));
}

TEST_CASE("pv_seg masks of rendered synthetic views lie on the painted dividers", "[training][pv_seg]") {
  // The synthetic renderer and the mask use the same camera: the image is brighter (white paint)
  // on the divider cells of the mask, drawn at full image resolution, than on the same cells moved
  // 3 px sideways. Dividers are dashed and worn, so the contrast is an average over 12 views.
  auto o = flexmap::testing::small_experiment();
  o.data().image_size({112, 196});
  const auto dataset = flexmap::data::make_dataset(o.data(), flexmap::data::Split::kTrain);
  const auto& ds = *dataset;
  double on = 0, beside = 0;
  int64_t n = 0;
  for (int64_t index = 0; index < 6; ++index) {
    const auto sample = ds.sample(index * 7, {{"CAM_FRONT", "CAM_BACK"}});
    for (const auto& view : sample.views) {
      auto image = torch::empty({3, 112, 196});
      flexmap::inference::copy_image(view.image, image, view.name);
      const auto grey = image.mean(0);  // [H, W]
      const auto divider = pv_seg_mask(view.gt, view.camera, 112, 196, 3, 1, view.name)[0] > 0.5;
      if (divider.sum().item<int64_t>() < 20) continue;
      on += grey.masked_select(divider).mean().item<double>();
      beside += 0.5 * (grey.masked_select(torch::roll(divider, {3}, {1})).mean().item<double>() +
                       grey.masked_select(torch::roll(divider, {-3}, {1})).mean().item<double>());
      ++n;
    }
  }
  REQUIRE(n >= 8);
  INFO("mean grey on dividers " << on / n << ", 3 px beside them " << beside / n << " (" << n << " views)");
  CHECK(on / n > beside / n + 0.015);
}
