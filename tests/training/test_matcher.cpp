#include <torch/torch.h>

#include <cmath>
#include <set>

#include "flexmap/core/error.h"
#include "flexmap/training/matcher.h"
#include "support/catch.h"
#include "support/view_elements.h"

using flexmap::geometry::ViewElement;
using namespace flexmap::training;

namespace {

const std::vector<double> kRange = {-30, -30, 30, 30};

ViewElement element_uv(int cls, const std::vector<std::pair<double, double>>& uv, bool closed) {
  return flexmap::testing::element_uv(cls, uv, closed, kRange);
}

// MapTR's focal cost for one query / class, in double.
double focal_cost(double logit, double alpha = 0.25, double gamma = 2.0) {
  const double p = 1 / (1 + std::exp(-logit)), eps = 1e-12;
  const double pos = -alpha * std::pow(1 - p, gamma) * std::log(p + eps);
  const double neg = -(1 - alpha) * std::pow(p, gamma) * std::log(1 - p + eps);
  return pos - neg;
}

}  // namespace

TEST_CASE("matching cost equals MapTR's focal + ordered L1 cost by hand", "[training][matcher]") {
  const std::vector<std::pair<double, double>> gt = {{0.1, 0.2}, {0.3, 0.4}, {0.5, 0.6}};
  const auto t = build_view_targets({element_uv(1, gt, false)}, kRange, 3, "ctx");
  const auto logits = torch::tensor({0.0, 0.5, -1.0, 2.0, -2.0, 0.3}, torch::kFloat32).view({2, 3});
  // Query 0 is close to the reversed GT, query 1 far from both orderings.
  const auto points =
      torch::tensor({0.5, 0.6, 0.3, 0.4, 0.12, 0.2, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9}, torch::kFloat32).view({2, 3, 2});
  const LossOptions o;  // match_cls_cost 2, match_pts_cost 5
  const auto bt = batch_targets({t}, 3, torch::kCPU);
  const auto costs = matching_costs(logits.view({1, 1, 2, 3}), points.view({1, 1, 2, 3, 2}), bt, o);
  REQUIRE(costs.cost.sizes() == torch::IntArrayRef({1, 1, 2, 1}));
  // L1 summed over the P x 2 coordinates: query 0 reversed = 0.02, forward = 0.4+0.4+0+0+0.38+0.4.
  const double l1_q0 = std::min(0.02, 1.58);
  const double l1_q1 = std::min(0.8 + 0.7 + 0.6 + 0.5 + 0.4 + 0.3, 0.4 + 0.3 + 0.6 + 0.5 + 0.8 + 0.7);
  const double expected_q0 = 2.0 * focal_cost(0.5) + 5.0 * l1_q0;
  const double expected_q1 = 2.0 * focal_cost(-2.0) + 5.0 * l1_q1;
  CHECK(std::abs(costs.cost[0][0][0][0].item<double>() - expected_q0) <= 1e-5);
  CHECK(std::abs(costs.cost[0][0][1][0].item<double>() - expected_q1) <= 1e-5);
  CHECK(costs.ordering[0][0][0][0].item<int64_t>() == 1);

  const auto m = match_view(logits, points, t, o, "ctx");
  REQUIRE(m.pred_idx.numel() == 1);
  CHECK(m.pred_idx[0].item<int64_t>() == 0);
  CHECK(m.gt_idx[0].item<int64_t>() == 0);
  CHECK(m.ordering_idx[0].item<int64_t>() == 1);
}

TEST_CASE("matcher picks the closest shift of a closed ring", "[training][matcher]") {
  const std::vector<std::pair<double, double>> ring = {{0.2, 0.2}, {0.5, 0.2}, {0.6, 0.5}, {0.3, 0.7}, {0.2, 0.2}};
  const auto t = build_view_targets({element_uv(1, ring, true)}, kRange, 5, "ctx");
  REQUIRE(t.orderings.size(1) == 8);
  torch::manual_seed(0);
  for (int64_t k = 0; k < 8; ++k) {
    const auto pred = (t.orderings[0][k] + 0.01 * torch::randn({5, 2})).unsqueeze(0);  // [1, 5, 2]
    const auto m = match_view(torch::zeros({1, 3}), pred, t, LossOptions(), "ctx");
    CHECK(m.ordering_idx[0].item<int64_t>() == k);
  }
}

TEST_CASE("match_views equals match_view on each view", "[training][matcher]") {
  torch::manual_seed(1);
  auto random_view = [](int64_t g) {
    std::vector<ViewElement> els;
    for (int64_t i = 0; i < g; ++i) {
      const auto uv = torch::rand({4, 2}, torch::kFloat64);
      std::vector<std::pair<double, double>> pts;
      for (int64_t j = 0; j < 4; ++j) pts.emplace_back(uv[j][0].item<double>(), uv[j][1].item<double>());
      const bool closed = i % 3 == 2;
      if (closed) pts.back() = pts.front();
      els.push_back(element_uv(static_cast<int>(i % 3), pts, closed));
    }
    return build_view_targets(els, kRange, 4, "view");
  };
  const std::vector<ViewTargets> targets = {random_view(3), random_view(0), random_view(5), random_view(9)};
  const int64_t V = 4, N = 7;
  const auto logits = torch::randn({V, N, 3});
  const auto points = torch::rand({V, N, 4, 2});
  const auto batched = match_views(logits, points, targets, LossOptions(), {"a", "b", "c", "d"});
  // The batched costs against a direct evaluation of every ordering of every GT.
  const auto bt = batch_targets(targets, 4, torch::kCPU);
  const auto costs = matching_costs(logits.unsqueeze(0), points.unsqueeze(0), bt, LossOptions());
  const auto l1 = (points.view({V, N, 1, 1, 8}) - bt.orderings.view({V, 1, 9, 6, 8}))
                      .abs()
                      .sum(4)
                      .masked_fill(bt.valid.view({V, 1, 9, 6}).logical_not(), 1e9);  // [V, N, G, O]
  const auto probs = torch::sigmoid(logits);
  const auto pos = -0.25 * (1 - probs).pow(2) * (probs + 1e-12).log();
  const auto neg = -0.75 * probs.pow(2) * (1 - probs + 1e-12).log();
  const auto cls = (pos - neg).gather(2, bt.labels.view({V, 1, 9}).expand({V, N, 9}));  // [V, N, G]
  const auto expected = 2.0 * cls + 5.0 * std::get<0>(l1.min(3));
  for (int64_t v = 0; v < V; ++v) {
    const int64_t g = bt.num_gt[v];
    if (g == 0) continue;
    CHECK((costs.cost[0][v].narrow(1, 0, g) - expected[v].narrow(1, 0, g)).abs().max().item<double>() <= 1e-5);
    CHECK(torch::equal(costs.ordering[0][v].narrow(1, 0, g), std::get<1>(l1.min(3))[v].narrow(1, 0, g)));
  }
  REQUIRE(batched.size() == 4);
  const std::vector<int64_t> expected_m = {3, 0, 5, 7};  // min(N, G)
  for (int64_t v = 0; v < V; ++v) {
    const auto single = match_view(logits[v], points[v], targets[v], LossOptions(), "v");
    CHECK(batched[v].pred_idx.numel() == expected_m[v]);
    CHECK(torch::equal(batched[v].pred_idx, single.pred_idx));
    CHECK(torch::equal(batched[v].gt_idx, single.gt_idx));
    CHECK(torch::equal(batched[v].ordering_idx, single.ordering_idx));
    // Each GT at most once; pred_idx ascending.
    const auto g = batched[v].gt_idx.accessor<int64_t, 1>();
    std::set<int64_t> distinct;
    for (int64_t k = 0; k < g.size(0); ++k) distinct.insert(g[k]);
    CHECK(static_cast<int64_t>(distinct.size()) == expected_m[v]);
    if (expected_m[v] > 1) CHECK((batched[v].pred_idx.diff() > 0).all().item<bool>());
  }
}

TEST_CASE("matcher errors and no-grad costs", "[training][matcher]") {
  const auto t = build_view_targets({element_uv(2, {{0.1, 0.1}, {0.2, 0.2}, {0.3, 0.3}}, false)}, kRange, 3, "c");
  SECTION("non-finite prediction names the view") {
    auto points = torch::rand({2, 4, 3, 2});
    points[1][2][0][0] = std::nan("");
    CHECK_THROWS_WITH(match_views(torch::zeros({2, 4, 3}), points, {t, t}, LossOptions(), {"tokA/F", "tokB/B"}),
                      Catch::Contains("tokB/B") && Catch::Contains("non-finite"));
  }
  SECTION("class beyond the model's classes") {
    CHECK_THROWS_WITH(match_view(torch::zeros({4, 2}), torch::rand({4, 3, 2}), t, LossOptions(), "tokC"),
                      Catch::Contains("tokC"));
  }
  SECTION("point count mismatch") {
    CHECK_THROWS_AS(match_view(torch::zeros({4, 3}), torch::rand({4, 5, 2}), t, LossOptions(), "c"), flexmap::Error);
  }
  SECTION("costs carry no grad") {
    const auto logits = torch::zeros({1, 1, 4, 3}).requires_grad_();
    const auto points = torch::rand({1, 1, 4, 3, 2}).requires_grad_();
    const auto costs = matching_costs(logits, points, batch_targets({t}, 3, torch::kCPU), LossOptions());
    CHECK_FALSE(costs.cost.requires_grad());
  }
  SECTION("no GT -> empty match") {
    const auto m = match_view(torch::zeros({4, 3}), torch::rand({4, 3, 2}), build_view_targets({}, kRange, 3, "e"),
                              LossOptions(), "e");
    CHECK(m.pred_idx.numel() == 0);
    CHECK(m.ordering_idx.scalar_type() == torch::kInt64);
  }
}
