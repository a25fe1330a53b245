#include "flexmap/core/error.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/pv_seg_targets.h"
#include "support/catch.h"
#include "support/train_test_support.h"

using namespace flexmap;
using namespace flexmap::training;

namespace {

std::shared_ptr<const data::Dataset> small_dataset() {
  return data::make_dataset(testing::small_experiment().data(), data::Split::kTrain);
}

data::DynamicBatchSampler sampler_for(const data::Dataset& ds, int64_t size_override = 0) {
  data::SamplerSettings so;
  so.camera_configs = {"front", "front_back"};
  so.num_frames = {1, 2};
  so.frames_per_batch = 4;
  const int64_t fps = ds.scenes().max_scene_length();
  return data::DynamicBatchSampler(ds.options().camera_configs(), so,
                                   size_override ? data::SceneLayout::uniform(size_override, fps) : ds.scenes());
}

}  // namespace

TEST_CASE("a training batch is time-major with the latest frame last", "[training][loader]") {
  const auto ds = small_dataset();
  data::BatchPlan plan;
  plan.camera_config = "front_back";
  plan.cameras = {"CAM_FRONT", "CAM_BACK"};
  plan.num_frames = 2;
  plan.samples = {3, 9};
  LoaderSettings lo;
  const auto b = build_batch(*ds, plan, lo);
  CHECK(b.images.sizes() == torch::IntArrayRef({2, 4, 3, 56, 98}));
  CHECK(b.images.min().item<double>() >= 0.0);
  CHECK(b.images.max().item<double>() <= 1.0);
  CHECK(b.stream_ids.equal(torch::tensor({0, 1, 0, 1}, torch::kInt64)));
  CHECK(b.time_ids.equal(torch::tensor({0, 0, 1, 1}, torch::kInt64)));
  REQUIRE(b.targets.size() == 8);
  CHECK(b.tokens[0] == ds->token(2));  // sequence 0, t = 0: the frame before sample 3
  CHECK(b.tokens[2] == ds->token(3));  // t = T-1: the sample itself
  CHECK(b.contexts[7] == ds->token(9) + "/CAM_BACK");
  // The image of (sequence 1, t = 1, CAM_BACK) is the dataset's rendering of that view.
  const auto sample = ds->sample(9, {plan.cameras});
  const auto& im = sample.views[1].image;
  const auto expected = torch::from_blob(const_cast<uint8_t*>(im.ptr<uint8_t>()), {im.rows, im.cols, 3}, torch::kUInt8)
                            .permute({2, 0, 1})
                            .to(torch::kFloat32) /
                        255.0;
  CHECK(torch::allclose(b.images[1][3], expected, 0, 1e-6));
  CHECK(b.targets[7].num_gt() == static_cast<int64_t>(sample.views[1].gt.size()));
  CHECK(!b.pv_seg.defined());  // no pv_seg targets unless asked for
  // With pv_seg targets: one mask per view, in the batch's order, as pv_seg_mask draws it.
  lo.pv_seg_size = {8, 14};
  const auto with_seg = build_batch(*ds, plan, lo);
  REQUIRE(with_seg.pv_seg.defined());
  CHECK(with_seg.pv_seg.sizes() == torch::IntArrayRef({2, 4, 3, 8, 14}));
  CHECK(torch::equal(with_seg.pv_seg[1][3], pv_seg_mask(sample.views[1].gt, sample.views[1].camera, 8, 14, 3, 1, "t")));
  CHECK(with_seg.pv_seg.sum().item<double>() > 0);
}

TEST_CASE("the prefetching loader returns the batches of a synchronous one in step order", "[training][loader]") {
  const auto ds = small_dataset();
  LoaderSettings sync;
  sync.num_workers = 0;
  LoaderSettings async;
  async.num_workers = 2;
  BatchLoader a(ds, sampler_for(*ds), sync, 5), b(ds, sampler_for(*ds), async, 5);
  for (int i = 0; i < 4; ++i) {
    const auto x = a.next(), y = b.next();
    CHECK(x.plan.step == 5 + i);
    CHECK(y.plan.step == 5 + i);
    CHECK(x.tokens == y.tokens);
    CHECK(torch::equal(x.images, y.images));
  }
}

TEST_CASE("a worker's error is rethrown for its step", "[training][loader]") {
  const auto ds = small_dataset();
  // A sampler that believes the set is larger: some plan asks for a sample that does not exist.
  const auto sampler = sampler_for(*ds, ds->size() * 50);
  int64_t bad = -1;
  for (int64_t step = 0; step < 100 && bad < 0; ++step) {
    for (const auto i : sampler.plan(step).samples) {
      if (i >= ds->size()) bad = step;
    }
  }
  REQUIRE(bad >= 0);
  LoaderSettings lo;
  lo.num_workers = 2;
  BatchLoader loader(ds, sampler, lo, bad);
  CHECK_THROWS_AS(loader.next(), flexmap::Error);
}
