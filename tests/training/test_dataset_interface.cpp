// The loader, the dynamic batch sampler and prediction over a dataset that is not the synthetic
// world: an in-memory one with scenes of 3, 17 and 41 frames (nuScenes scenes have 30 to 41).
#include <map>
#include <set>

#include "flexmap/data/batch_sampler.h"
#include "flexmap/inference/predict.h"
#include "flexmap/training/batch_loader.h"
#include "support/catch.h"
#include "support/memory_dataset.h"
#include "support/train_test_support.h"

using namespace flexmap;
using flexmap::testing::MemoryDataset;

namespace {

const std::vector<int64_t> kScenes = {3, 17, 41};  // indices 0-2, 3-19, 20-60

std::shared_ptr<const MemoryDataset> memory_dataset() {
  return std::make_shared<const MemoryDataset>(testing::small_experiment().data(), kScenes);
}

// front and front_back with the given choices of T, frames_per_batch frames per step.
data::DynamicBatchSampler sampler_over(const data::Dataset& ds, std::vector<int64_t> num_frames,
                                       int64_t frames_per_batch) {
  data::SamplerSettings so;
  so.camera_configs = {"front", "front_back"};
  so.num_frames = std::move(num_frames);
  so.frames_per_batch = frames_per_batch;
  so.max_frames_per_sequence = frames_per_batch;
  return data::DynamicBatchSampler(ds.options().camera_configs(), so, ds.scenes());
}

}  // namespace

TEST_CASE("scene layout: scenes of any length, positions and the rule at a scene's start", "[data][dataset]") {
  const data::SceneLayout layout(kScenes);
  CHECK(layout.size() == 61);
  CHECK(layout.num_scenes() == 3);
  CHECK(layout.max_scene_length() == 41);
  CHECK(layout.scene_of(0) == 0);
  CHECK(layout.scene_of(2) == 0);
  CHECK(layout.scene_of(3) == 1);
  CHECK(layout.scene_of(19) == 1);
  CHECK(layout.scene_of(20) == 2);
  CHECK(layout.scene_of(60) == 2);
  CHECK(layout.position(19) == 16);
  CHECK(layout.position(20) == 0);
  // A sequence ends at the sample and never crosses into the previous scene: at a scene's start it
  // holds only the frames that exist.
  CHECK(layout.sequence(5, 3) == std::vector<int64_t>{3, 4, 5});
  CHECK(layout.sequence(4, 3) == std::vector<int64_t>{3, 4});
  CHECK(layout.sequence(3, 3) == std::vector<int64_t>{3});
  CHECK(layout.sequence(60, 1) == std::vector<int64_t>{60});
  CHECK(layout.has_context(5, 3));
  CHECK_FALSE(layout.has_context(4, 3));
  CHECK_THROWS_AS(layout.scene_of(61), Error);
  CHECK_THROWS_AS(layout.scene_of(-1), Error);
  CHECK_THROWS_AS(data::SceneLayout({4, 0}), Error);
  // The synthetic world's layout: equal scenes, the last one shorter.
  const auto uniform = data::SceneLayout::uniform(10, 4);
  CHECK(uniform.num_scenes() == 3);
  CHECK(uniform.scene_length(2) == 2);
}

TEST_CASE("the batch sampler draws only full sequences from scenes of 3, 17 and 41 frames",
          "[data][dataset][sampler]") {
  const auto ds = memory_dataset();
  const auto sampler = sampler_over(*ds, {1, 3, 20}, 40);
  std::map<int64_t, std::set<int64_t>> scenes_by_t;
  for (int64_t step = 0; step < 400; ++step) {
    const auto plan = sampler.plan(step);
    for (const int64_t i : plan.samples) {
      REQUIRE(i >= 0);
      REQUIRE(i < 61);
      CHECK(ds->scenes().has_context(i, plan.num_frames));
      scenes_by_t[plan.num_frames].insert(ds->scenes().scene_of(i));
    }
  }
  CHECK(scenes_by_t[1] == std::set<int64_t>{0, 1, 2});
  CHECK(scenes_by_t[3] == std::set<int64_t>{0, 1, 2});
  CHECK(scenes_by_t[20] == std::set<int64_t>{2});  // only the 41-frame scene has 20-frame sequences
  // A T longer than every scene is never drawn.
  const auto short_scenes = sampler_over(*ds, {1, 42}, 84);
  for (const auto& c : short_scenes.choices()) CHECK(c.num_frames == 1);
}

TEST_CASE("the loader builds a batch from the interface: the sequence's frames oldest first",
          "[training][loader][dataset]") {
  const auto ds = memory_dataset();
  data::BatchPlan plan;
  plan.camera_config = "front_back";
  plan.cameras = {"CAM_FRONT", "CAM_BACK"};
  plan.num_frames = 3;
  plan.samples = {5, 60};
  training::LoaderSettings lo;
  const auto b = training::build_batch(*ds, plan, lo);
  REQUIRE(b.images.sizes() == torch::IntArrayRef({2, 6, 3, 56, 98}));
  // s = t*V + v: sequence 0 holds 3, 4, 5; sequence 1 holds 58, 59, 60.
  const std::vector<int64_t> want = {3, 3, 4, 4, 5, 5, 58, 58, 59, 59, 60, 60};
  for (size_t k = 0; k < want.size(); ++k) {
    CHECK(b.tokens[k] == ds->token(want[k]));
    const int64_t i = static_cast<int64_t>(k) / 6, s = static_cast<int64_t>(k) % 6;
    CHECK(b.images[i][s][0][0][0].item<float>() == Approx(MemoryDataset::red(want[k]) / 255.0).margin(1e-6));
    CHECK(b.images[i][s][1][0][0].item<float>() == Approx((s % 2 == 0 ? 10 : 20) / 255.0).margin(1e-6));
  }
  CHECK(b.contexts[1] == "mem-3/CAM_BACK");
  CHECK(b.targets[0].labels.size(0) == 1);
  // A planned sample without T-1 predecessors in its scene is an error naming it.
  plan.samples = {4};
  CHECK_THROWS_WITH(training::build_batch(*ds, plan, lo),
                    Catch::Contains("sample 4") && Catch::Contains("predecessors"));
}

TEST_CASE("a prefetching loader over the interface returns the sampler's plans in step order",
          "[training][loader][dataset]") {
  const auto ds = memory_dataset();
  const auto sampler = sampler_over(*ds, {1, 2, 17}, 34);
  training::LoaderSettings lo;
  lo.num_workers = 2;
  training::BatchLoader loader(ds, sampler, lo, 7);
  for (int64_t step = 7; step < 15; ++step) {
    const auto batch = loader.next();
    const auto plan = sampler.plan(step);
    CHECK(batch.plan.samples == plan.samples);
    const int64_t s = plan.frames_per_sequence();
    for (size_t i = 0; i < plan.samples.size(); ++i) {
      // The last frame of each sequence is the planned sample itself.
      CHECK(batch.tokens[(i + 1) * static_cast<size_t>(s) - 1] == ds->token(plan.samples[i]));
    }
  }
}

TEST_CASE("prediction over the interface: one frame per view, shorter sequences at scene starts",
          "[training][predict][dataset]") {
  const auto ds = memory_dataset();
  auto o = testing::small_experiment();
  torch::manual_seed(0);
  model::FlexMap net(o.model());
  inference::PredictSettings po;
  po.top_k = 4;
  po.num_frames = 2;
  po.sample_stride = 1;
  po.num_samples = 5;  // samples 0..4: 0 and 3 start a scene
  ds->clear_log();
  const auto set = inference::predict_dataset(net, *ds, {"CAM_FRONT", "CAM_BACK"}, po);
  REQUIRE(set.predictions.frames.size() == 10);
  REQUIRE(set.ground_truth.frames.size() == 10);
  // Frames loaded: 0 alone, then (0, 1), (1, 2), 3 alone (a new scene), then (3, 4).
  CHECK(ds->loaded() == std::vector<int64_t>{0, 0, 1, 1, 2, 3, 3, 4});
  for (size_t k = 0; k < 10; ++k) {
    const int64_t index = static_cast<int64_t>(k / 2);
    CHECK(set.predictions.frames[k].sample == ds->token(index));
    CHECK(set.predictions.frames[k].view == (k % 2 == 0 ? "CAM_FRONT" : "CAM_BACK"));
    CHECK(set.predictions.frames[k].elements.size() == 4);
    const auto& gt = set.ground_truth.frames[k];
    CHECK(gt.scene == (index < 3 ? "scene-3" : "scene-17"));
    REQUIRE(gt.elements.size() == 1);
    CHECK(gt.elements[0].points.size() == static_cast<size_t>(o.data().gt().eval_num_points()));
    CHECK(gt.elements[0].points[0].x() == Approx(static_cast<double>(index) - 10.0));
  }
}
