#include <set>

#include <torch/torch.h>

#include "flexmap/model/layers/activation_checkpoint.h"
#include "flexmap/model/vggt/aggregator.h"
#include "support/catch.h"
#include "support/vggt_fixture.h"

using namespace flexmap::model;
using namespace flexmap::model::vggt;

namespace {

// Number of checkpointed blocks in the autograd graph behind `t`.
int64_t count_checkpoint_nodes(const torch::Tensor& t) {
  std::vector<torch::autograd::Node*> todo = {t.grad_fn().get()};
  std::set<torch::autograd::Node*> seen;
  int64_t count = 0;
  while (!todo.empty()) {
    auto* node = todo.back();
    todo.pop_back();
    if (!node || !seen.insert(node).second) continue;
    if (node->name().find("CheckpointFunction") != std::string::npos) ++count;
    for (const auto& edge : node->next_edges()) todo.push_back(edge.function.get());
  }
  return count;
}

}  // namespace

TEST_CASE("checkpoint: same output and gradients as the plain function", "[model][checkpoint]") {
  torch::manual_seed(0);
  auto w = torch::randn({6, 6}, torch::requires_grad());
  const TensorFn fn = [&](const torch::Tensor& x) { return torch::tanh(torch::mm(x, w)).pow(2); };
  auto x = torch::randn({4, 6}, torch::requires_grad());
  const auto y_ref = fn(x);
  y_ref.sum().backward();
  const auto gx = x.grad().clone(), gw = w.grad().clone();
  x.mutable_grad().zero_();
  w.mutable_grad().zero_();
  const auto y = checkpoint(fn, x, {w});
  CHECK(torch::allclose(y, y_ref));
  y.sum().backward();
  CHECK(torch::allclose(x.grad(), gx, 1e-6, 1e-6));
  CHECK(torch::allclose(w.grad(), gw, 1e-6, 1e-6));
}

TEST_CASE("checkpoint: parameter gradients flow when the input needs none", "[model][checkpoint]") {
  auto w = torch::ones({3}, torch::requires_grad());
  const auto y = checkpoint([&](const torch::Tensor& x) { return x * w; }, torch::full({3}, 2.0), {w});
  REQUIRE(y.requires_grad());
  y.sum().backward();
  CHECK(torch::allclose(w.grad(), torch::full({3}, 2.0)));
}

TEST_CASE("aggregator: gradients with and without activation checkpointing agree to 1e-5", "[model][checkpoint]") {
  torch::manual_seed(0);
  auto o = flexmap::testing::tiny_options();
  o.frozen(false);
  Aggregator plain(o);
  o.activation_checkpointing(true);
  Aggregator ckpt(o);
  {
    torch::NoGradGuard ng;
    const auto src = plain->named_parameters();
    for (auto& p : ckpt->named_parameters()) p.value().copy_(src[p.key()] + 0.0);
    for (auto& p : ckpt->named_parameters()) {  // non-trivial values everywhere
      const auto noise = torch::randn_like(p.value()) * 0.05;
      p.value().add_(noise);
      src[p.key()].add_(noise);
    }
  }
  const auto images = torch::rand({2, 3, 3, 28, 42});
  auto loss = [](const AggregatorOutput& out) {
    auto l = out.camera_tokens.pow(2).sum();
    for (const auto& t : out.layers) l = l + (t * t.detach().sin()).sum();
    return l;
  };
  const auto out_plain = plain(images), out_ckpt = ckpt(images);
  CHECK(torch::allclose(out_plain.layers[1], out_ckpt.layers[1], 1e-5, 1e-6));
  CHECK(count_checkpoint_nodes(out_ckpt.camera_tokens) == 2 * o.depth() + o.patch_embed().depth());
  CHECK(count_checkpoint_nodes(out_plain.camera_tokens) == 0);
  loss(out_plain).backward();
  loss(out_ckpt).backward();
  const auto gp = plain->named_parameters();
  double worst = 0.0;
  int64_t with_grad = 0;
  for (const auto& p : ckpt->named_parameters()) {
    const auto& ref = gp[p.key()].grad();
    if (!ref.defined()) continue;
    REQUIRE(p.value().grad().defined());
    ++with_grad;
    worst =
        std::max(worst, (p.value().grad() - ref).abs().max().item<double>() / (1.0 + ref.abs().max().item<double>()));
  }
  INFO("worst gradient difference " << worst);
  CHECK(with_grad > 10);
  CHECK(worst <= 1e-5);
}
