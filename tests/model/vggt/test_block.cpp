#include <torch/torch.h>

#include "flexmap/model/vggt/block.h"
#include "support/catch.h"

using namespace flexmap::model;
using namespace flexmap::model::vggt;

TEST_CASE("block: x + ls1(attn(norm1 x)) then + ls2(mlp(norm2 x)) and input untouched", "[model][block]") {
  torch::manual_seed(0);
  Block block(BlockOptions(32, 4).qk_norm(true).init_values(0.5));
  const auto x = torch::randn({2, 11, 32});
  const auto rope = make_rope_tables(frame_positions(1, 2, 5), 8, 100.0, torch::kFloat32);
  const auto y1 = x + block->attn(block->norm1(x), rope) * block->ls1->gamma;
  const auto ref = y1 + block->mlp(block->norm2(y1)) * block->ls2->gamma;
  CHECK(torch::allclose(block(x, rope), ref, 1e-5, 1e-6));
  const auto copy = x.clone();
  torch::NoGradGuard no_grad;
  const int threads = at::get_num_threads();
  for (const int n : {1, 2}) {  // operator-wise (1 thread) and row-parallel (2 threads) paths
    at::set_num_threads(n);
    CHECK(torch::allclose(block(x, rope), ref, 1e-5, 1e-6));
    CHECK(torch::allclose(block->forward_rows(x, rope), ref, 1e-5, 1e-6));
    CHECK(torch::equal(x, copy));
  }
  at::set_num_threads(threads);
  Block plain(BlockOptions(32, 4));  // no qk_norm, no RoPE (the DINOv2 blocks)
  CHECK(torch::allclose(plain->forward_rows(x, {}), plain->forward(x), 1e-5, 1e-6));
}

TEST_CASE("block keys and eps follow the official layout", "[model][block]") {
  Block block(BlockOptions(16, 2).mlp_ratio(4.0).norm_eps(1e-6));
  const auto p = block->named_parameters();
  for (const auto* key : {"norm1.weight", "norm1.bias", "attn.qkv.weight", "attn.proj.bias", "ls1.gamma",
                          "norm2.weight", "mlp.fc1.weight", "mlp.fc2.bias", "ls2.gamma"}) {
    CHECK(p.contains(key));
  }
  CHECK(p["mlp.fc1.weight"].sizes() == torch::IntArrayRef({64, 16}));
  CHECK(block->norm1->options.eps() == 1e-6);
}
