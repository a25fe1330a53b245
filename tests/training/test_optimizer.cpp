#include <torch/torch.h>

#include <algorithm>

#include "flexmap/core/error.h"
#include "flexmap/training/optimizer.h"
#include "support/catch.h"

using namespace flexmap::training;

namespace {

struct TinyImpl : torch::nn::Module {
  TinyImpl() {
    proj = register_module("proj", torch::nn::Linear(4, 3));
    norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({3})));
    instance_embed = register_module("instance_embed", torch::nn::Embedding(5, 3));
    pos_embed = register_parameter("pos_embed", torch::zeros({1, 5, 3}));
    frozen = register_parameter("frozen", torch::ones({3, 3}), /*requires_grad=*/false);
    patch_embed = register_module("patch_embed", torch::nn::Sequential());
    patch_embed->push_back("fc", torch::nn::Linear(3, 3));
  }
  torch::nn::Linear proj{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  torch::nn::Embedding instance_embed{nullptr};
  torch::nn::Sequential patch_embed{nullptr};
  torch::Tensor pos_embed, frozen;
};
TORCH_MODULE(Tiny);

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

TEST_CASE("is_no_decay rule", "[training][optimizer]") {
  const auto matrix = torch::zeros({4, 4});
  CHECK(is_no_decay("decoder.layers.0.ffn.fc1.bias", torch::zeros({4})));
  CHECK(is_no_decay("x.norm1.weight", torch::zeros({4})));
  CHECK(is_no_decay("x.q_norm.weight", matrix));  // ends with norm.weight
  CHECK(is_no_decay("aggregator.camera_token", matrix));
  CHECK(is_no_decay("aggregator.patch_embed.pos_embed", matrix));
  CHECK(is_no_decay("decoder.instance_embed.weight", matrix));
  CHECK(is_no_decay("register_tokens", matrix));
  CHECK_FALSE(is_no_decay("decoder.layers.0.ffn.fc1.weight", matrix));
  CHECK_FALSE(is_no_decay("aggregator.patch_embed.blocks.0.attn.qkv.weight", matrix));
  CHECK_FALSE(is_no_decay("embedder.layers.0.fc.weight", matrix));  // "embed" three levels up
}

TEST_CASE("split_parameters groups a small module and leaves frozen ones out", "[training][optimizer]") {
  Tiny m;
  const auto g = split_parameters(*m);
  CHECK(g.decay_names == std::vector<std::string>{"proj.weight", "patch_embed.fc.weight"});
  CHECK(g.no_decay.size() == 6);
  for (const auto* name :
       {"proj.bias", "norm.weight", "norm.bias", "instance_embed.weight", "pos_embed", "patch_embed.fc.bias"})
    CHECK(contains(g.no_decay_names, name));
  CHECK_FALSE(contains(g.no_decay_names, "frozen"));
  CHECK_FALSE(contains(g.decay_names, "frozen"));
  CHECK(g.decay[0].is_same(m->proj->weight));
}

TEST_CASE("make_optimizer: AdamW decays only the decay group", "[training][optimizer]") {
  torch::manual_seed(0);
  Tiny m;
  const auto o = OptimizerOptions().lr(0.1).weight_decay(0.5);
  auto opt = make_optimizer(*m, o);
  REQUIRE(opt->param_groups().size() == 2);
  const auto& decay_opts = static_cast<const torch::optim::AdamWOptions&>(opt->param_groups()[0].options());
  const auto& no_decay_opts = static_cast<const torch::optim::AdamWOptions&>(opt->param_groups()[1].options());
  CHECK(decay_opts.weight_decay() == 0.5);
  CHECK(no_decay_opts.weight_decay() == 0.0);
  CHECK(opt->param_groups()[0].params().size() == 2);
  CHECK(opt->param_groups()[1].params().size() == 6);

  const auto w0 = m->proj->weight.detach().clone();
  const auto b0 = m->proj->bias.detach().clone();
  const auto e0 = m->instance_embed->weight.detach().clone();
  for (auto& p : m->parameters())
    if (p.requires_grad()) p.mutable_grad() = torch::zeros_like(p);
  opt->step();
  // Zero gradients: the Adam update is 0, so only the decoupled decay w *= 1 - lr * wd acts.
  CHECK((m->proj->weight.detach() - w0 * (1 - 0.1 * 0.5)).abs().max().item<double>() <= 1e-7);
  CHECK((m->proj->bias.detach() - b0).abs().max().item<double>() == 0.0);
  CHECK((m->instance_embed->weight.detach() - e0).abs().max().item<double>() == 0.0);
  CHECK(m->frozen.equal(torch::ones({3, 3})));

  CHECK_THROWS_AS(make_optimizer(*m, OptimizerOptions().betas({0.9, 1.0})), flexmap::Error);
  CHECK_THROWS_AS(make_optimizer(*m, OptimizerOptions().betas({0.9})), flexmap::Error);
}

TEST_CASE("clip_gradients returns the total norm and clips", "[training][optimizer]") {
  auto a = torch::zeros({2}, torch::requires_grad());
  auto b = torch::zeros({1}, torch::requires_grad());
  auto c = torch::zeros({1}, torch::requires_grad());  // no gradient: ignored
  auto set = [&] {
    a.mutable_grad() = torch::tensor({3.0f, 0.0f});
    b.mutable_grad() = torch::tensor({4.0f});
  };
  set();
  CHECK(std::abs(clip_gradients({a, b, c}, 0.0) - 5.0) <= 1e-6);  // only measures
  CHECK(b.grad().item<double>() == 4.0);
  CHECK(std::abs(clip_gradients({a, b, c}, 1.0) - 5.0) <= 1e-6);
  const double clipped = std::sqrt(a.grad().square().sum().item<double>() + b.grad().square().sum().item<double>());
  CHECK(std::abs(clipped - 1.0) <= 1e-5);
  set();
  CHECK(std::abs(clip_gradients({a, b}, 10.0) - 5.0) <= 1e-6);  // below the limit: unchanged
  CHECK(b.grad().item<double>() == 4.0);

  torch::optim::AdamW opt(std::vector<torch::Tensor>{a, b, c});
  set();
  CHECK(std::abs(clip_gradients(opt, 0.0) - 5.0) <= 1e-6);
}
