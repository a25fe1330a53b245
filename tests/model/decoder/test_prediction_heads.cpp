#include <torch/torch.h>

#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/prediction_heads.h"
#include "support/catch.h"

using namespace flexmap::model;

TEST_CASE("prediction heads follow MapTR's branch layout and prior bias", "[model][decoder][heads]") {
  auto cls = make_cls_branch(16, 3, 0.01);
  auto reg = make_reg_branch(16);
  const auto cp = cls->named_parameters();
  for (const auto* key :
       {"0.weight", "0.bias", "1.weight", "1.bias", "3.weight", "3.bias", "4.weight", "4.bias", "6.weight", "6.bias"}) {
    CHECK(cp.contains(key));
  }
  CHECK(cp.size() == 10);
  CHECK(cp["6.weight"].sizes() == torch::IntArrayRef({3, 16}));
  CHECK(std::abs(cp["6.bias"][1].item<double>() - (-std::log(99.0))) <= 1e-6);
  const auto rp = reg->named_parameters();
  for (const auto* key : {"0.weight", "0.bias", "2.weight", "2.bias", "4.weight", "4.bias"}) CHECK(rp.contains(key));
  CHECK(rp.size() == 6);
  CHECK(rp["4.weight"].sizes() == torch::IntArrayRef({2, 16}));
  CHECK_THROWS_AS(make_cls_branch(16, 3, 1.0), flexmap::Error);
}

TEST_CASE("apply_heads classifies the mean point query and squashes points into (0, 1)", "[model][decoder][heads]") {
  torch::manual_seed(0);
  auto cls = make_cls_branch(8, 3, 0.05);
  auto reg = make_reg_branch(8);
  const auto hidden = torch::randn({2, 4, 5, 8}) * 3;  // [BS, N, P, C]
  const auto out = apply_heads(*cls, *reg, hidden);
  REQUIRE(out.logits.sizes() == torch::IntArrayRef({2, 4, 3}));
  REQUIRE(out.points.sizes() == torch::IntArrayRef({2, 4, 5, 2}));
  CHECK((out.logits - cls->forward(hidden.mean(2))).abs().max().item<double>() <= 1e-6);
  // per-point regression: point j of instance i depends on its own query only
  CHECK((out.points[1][2][3] - torch::sigmoid(reg->forward(hidden[1][2][3]))).abs().max().item<double>() <= 1e-6);
  CHECK(out.points.min().item<double>() > 0);
  CHECK(out.points.max().item<double>() < 1);
  CHECK_THROWS_AS(apply_heads(*cls, *reg, torch::zeros({2, 4, 8})), flexmap::Error);
}
