#include <torch/torch.h>

#include "flexmap/model/layers/layers.h"
#include "support/catch.h"

using namespace flexmap::model;

TEST_CASE("linear_tokens equals torch::nn::Linear on [B, N, C]", "[model][layers]") {
  torch::manual_seed(0);
  torch::nn::Linear lin(8, 12);
  const auto x = torch::randn({2, 5, 8});
  CHECK(torch::allclose(linear_tokens(x, lin->weight, lin->bias), lin(x), 1e-6, 1e-6));
  CHECK(torch::allclose(linear_tokens(x.transpose(0, 1), lin->weight, lin->bias), lin(x.transpose(0, 1)), 1e-6, 1e-6));
  TokenLinear tok(8, 12);
  CHECK(tok->named_parameters().contains("weight"));
  CHECK(tok->bias.sizes() == torch::IntArrayRef({12}));
  CHECK(tok->weight.abs().max().item<double>() <= 0.04);
  CHECK(torch::allclose(tok(x), torch::nn::functional::linear(x, tok->weight, tok->bias), 1e-6, 1e-6));
}

TEST_CASE("Mlp is fc2(gelu(fc1(x))) with exact GELU, in place or not", "[model][layers]") {
  torch::manual_seed(0);
  Mlp mlp(8, 16);
  const auto x = torch::randn({3, 4, 8});
  const auto ref = mlp->fc2(torch::gelu(mlp->fc1(x)));
  CHECK(torch::allclose(mlp(x), ref, 1e-6, 1e-6));
  torch::NoGradGuard no_grad;
  CHECK(torch::allclose(mlp(x), ref, 1e-6, 1e-6));
}

TEST_CASE("LayerScale multiplies by gamma and has the official key", "[model][layers]") {
  LayerScale ls(4, 0.5);
  CHECK(ls->named_parameters().contains("gamma"));
  const auto x = torch::ones({2, 4});
  CHECK(torch::allclose(ls(x.clone()), x * 0.5));
}
