#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/inference/predict.h"
#include "support/catch.h"
#include "support/train_test_support.h"

using namespace flexmap;
using flexmap::experiment::ExperimentOptions;

TEST_CASE("decode_view keeps the top-k (query, class) pairs in metres", "[training][predict]") {
  // 2 queries x 3 classes; scores sigmoid(logit).
  const auto logits = torch::tensor({{0.0f, 3.0f, -1.0f}, {2.0f, -5.0f, 1.0f}});
  const auto points = torch::tensor({{{0.0f, 0.0f}, {1.0f, 1.0f}}, {{0.5f, 0.25f}, {0.75f, 1.0f}}});
  const auto out = inference::decode_view(logits, points, 3, {-30, -20, 30, 20});
  REQUIRE(out.size() == 3);
  CHECK(out[0].cls == 1);  // query 0, class 1 (logit 3)
  CHECK(out[0].score == Approx(1.0 / (1.0 + std::exp(-3.0))).epsilon(1e-6));
  CHECK(out[0].points[1].x() == Approx(30.0));
  CHECK(out[0].points[1].y() == Approx(20.0));
  CHECK(out[1].cls == 0);  // query 1, class 0 (logit 2)
  CHECK(out[1].points[0].x() == Approx(0.0).margin(1e-5));
  CHECK(out[1].points[0].y() == Approx(-10.0));
  CHECK(out[2].cls == 2);  // query 1, class 2 (logit 1)
  CHECK(inference::decode_view(logits, points, 100, {-30, -20, 30, 20}).size() == 6);
}

namespace {

// The small experiment's untrained model (seed 0) and its val split.
struct SmallModel {
  ExperimentOptions o = testing::small_experiment();
  model::FlexMap net{nullptr};
  std::shared_ptr<const data::Dataset> ds = data::make_dataset(o.data(), data::Split::kVal);
  SmallModel() {
    torch::manual_seed(0);
    net = model::FlexMap(o.model());
  }
};

}  // namespace

TEST_CASE("predict_dataset writes one frame per view of the latest timestamp, with GT metadata",
          "[training][predict]") {
  SmallModel m;
  auto& [o, net, ds_ptr] = m;
  const data::Dataset& ds = *ds_ptr;
  inference::PredictSettings po;
  po.top_k = 4;
  po.num_frames = 2;
  po.num_samples = 3;
  const auto set = inference::predict_dataset(net, ds, {"CAM_FRONT", "CAM_BACK"}, po);
  REQUIRE(set.predictions.frames.size() == 6);
  REQUIRE(set.ground_truth.frames.size() == 6);
  CHECK(set.predictions.frames[3].sample == ds.token(1));
  CHECK(set.predictions.frames[3].view == "CAM_BACK");
  for (const auto& f : set.predictions.frames) CHECK(f.elements.size() == 4);
  for (const auto& g : set.ground_truth.frames) {
    CHECK(g.camera.has_value());
    CHECK(g.ego_pose.has_value());
    for (const auto& e : g.elements) CHECK(static_cast<int64_t>(e.points.size()) == o.data().gt().eval_num_points());
  }
}

TEST_CASE("predicted_indices takes every k-th sample, at most num_samples of them", "[training][predict]") {
  inference::PredictSettings po;
  CHECK(inference::predicted_indices(4, po) == std::vector<int64_t>{0, 1, 2, 3});
  po.sample_stride = 3;
  CHECK(inference::predicted_indices(10, po) == std::vector<int64_t>{0, 3, 6, 9});
  CHECK(inference::predicted_indices(9, po) == std::vector<int64_t>{0, 3, 6});
  po.num_samples = 2;
  CHECK(inference::predicted_indices(10, po) == std::vector<int64_t>{0, 3});
  CHECK(inference::predicted_indices(0, po).empty());
  po.sample_stride = 0;
  CHECK_THROWS_WITH(inference::predicted_indices(10, po), Catch::Contains("eval.sample_stride: must be >= 1, got 0"));
}

TEST_CASE("predict_dataset with a stride scores samples 0, k, 2k with their own context", "[training][predict]") {
  SmallModel m;
  auto& net = m.net;
  const data::Dataset& ds = *m.ds;
  inference::PredictSettings po;
  po.top_k = 3;
  po.num_frames = 2;
  po.num_samples = 1;
  const auto all = inference::predict_dataset(net, ds, {"CAM_FRONT"}, po);  // sample 0 only
  po.sample_stride = 2;
  po.num_samples = 0;
  const auto strided = inference::predict_dataset(net, ds, {"CAM_FRONT"}, po);
  const auto want = inference::predicted_indices(ds.size(), po);
  REQUIRE(want.size() >= 2);
  REQUIRE(strided.predictions.frames.size() == want.size());
  for (size_t i = 0; i < want.size(); ++i) CHECK(strided.predictions.frames[i].sample == ds.token(want[i]));
  // Sample 0 is the same prediction either way (no context before the first frame of a scene).
  const auto& a = all.predictions.frames[0].elements;
  const auto& b = strided.predictions.frames[0].elements;
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) CHECK(a[i].score == Approx(b[i].score).margin(1e-6));
}
