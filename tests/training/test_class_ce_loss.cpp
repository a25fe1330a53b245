#include <torch/torch.h>

#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/training/class_ce_loss.h"
#include "flexmap/training/losses.h"
#include "flexmap/training/targets.h"
#include "support/catch.h"

using flexmap::geometry::ViewElement;
using namespace flexmap::training;

namespace {

const std::vector<double> kRange = {-30, -30, 30, 30};

ViewElement open_element(int cls, const std::vector<Eigen::Vector2d>& points) {
  ViewElement e;
  e.cls = cls;
  e.points = points;
  return e;
}

}  // namespace

TEST_CASE("compute_loss reports its matched pairs in the layout class_ce_loss reads", "[training][aux]") {
  // N = 3 queries; query 2 predicts the GT reversed, so every layer matches it with ordering 1.
  const auto e = open_element(2, {{-2, 5}, {-2, 15}, {-2, 25}});
  auto t = build_view_targets({e}, kRange, 3, "v");
  const int64_t L = 2, N = 3, P = 3;
  auto points = torch::rand({L, 1, 1, N, P, 2});
  points.select(3, 2).copy_(t.orderings[0][1].view({1, 1, 1, P, 2}).expand({L, 1, 1, P, 2}));
  const auto logits = torch::zeros({L, 1, 1, N, 3});
  const auto terms = compute_loss(logits, points, {t}, {"v"}, LossOptions(), kRange);
  const auto& m = terms.matched;
  CHECK(m.L == L);
  CHECK(m.V == 1);
  CHECK(m.N == N);
  REQUIRE(m.pred.numel() == L);
  for (int64_t l = 0; l < L; ++l) {
    CHECK(m.pred[l].item<int64_t>() == l * N + 2);
    CHECK(m.gt[l].item<int64_t>() == 1);  // (v G + g) O + o with o = 1
    CHECK(m.group[l].item<int64_t>() == l);
  }
  // class_ce_loss reads the GT's class through that layout: logits favouring class 2 for query 2
  // give a smaller loss than logits favouring class 0.
  auto good = torch::zeros({L, 1, 1, N, 3}), bad = good.clone();
  good.select(3, 2).select(3, 2).fill_(3.0);
  bad.select(3, 2).select(3, 0).fill_(3.0);
  CHECK(class_ce_loss(good, m).item<double>() < 0.1);
  CHECK(class_ce_loss(bad, m).item<double>() > 3.0);
}

TEST_CASE("class_ce_loss is the softmax cross-entropy of the matched queries' classes", "[training][aux]") {
  // One view, N = 2 queries, one GT of class 2 matched to query 0 (ordering 0).
  MatchedPairs m;
  m.labels = torch::tensor({int64_t{2}}).view({1, 1});
  m.L = 1;
  m.V = 1;
  m.N = 2;
  m.G = 1;
  m.O = 2;
  m.pred = torch::tensor({int64_t{0}});
  m.gt = torch::tensor({int64_t{0}});
  m.group = torch::tensor({int64_t{0}});
  m.norm = torch::ones({1, 1});
  auto logits = torch::tensor({1.0f, 0.0f, 2.0f, 5.0f, 5.0f, 5.0f}).view({1, 1, 1, 2, 3}).requires_grad_(true);
  const auto loss = class_ce_loss(logits, m);
  const double expected = -(2.0 - std::log(std::exp(1.0) + std::exp(0.0) + std::exp(2.0)));
  CHECK(loss.item<double>() == Approx(expected).epsilon(1e-6));
  loss.backward();
  CHECK(logits.grad()[0][0][0][1].abs().sum().item<double>() == 0);                   // query 1 is unmatched
  CHECK(logits.grad()[0][0][0][0].sum().item<double>() == Approx(0.0).margin(1e-6));  // softmax: shift-invariant
  MatchedPairs none = m;
  none.pred = none.gt = none.group = torch::Tensor();
  CHECK(class_ce_loss(logits, none).item<double>() == 0.0);
  m.labels = torch::tensor({int64_t{3}}).view({1, 1});
  CHECK_THROWS_AS(class_ce_loss(logits, m), flexmap::Error);
}
