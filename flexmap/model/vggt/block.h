#pragma once
// Transformer block of VGGT / DINOv2 (vggt/layers/block.py): pre-norm residual attention and MLP,
// each scaled by LayerScale:
//   x = x + ls1(attn(norm1(x), rope));  x = x + ls2(mlp(norm2(x)))
// Keys: norm1, attn.{qkv,q_norm,k_norm,proj}, ls1.gamma, norm2, mlp.{fc1,fc2}, ls2.gamma.
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/layers/attention.h"
#include "flexmap/model/layers/layers.h"
#include "flexmap/model/layers/rope.h"

namespace flexmap::model::vggt {

struct BlockOptions {
  BlockOptions(int64_t dim, int64_t num_heads) : dim_(dim), num_heads_(num_heads) {}
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, num_heads);
  TORCH_ARG(double, mlp_ratio) = 4.0;
  TORCH_ARG(double, norm_eps) = 1e-5;  // aggregator blocks 1e-5, DINOv2 blocks 1e-6
  TORCH_ARG(bool, qk_norm) = false;
  TORCH_ARG(double, init_values) = 0.01;  // LayerScale initial gamma
};

class BlockImpl : public torch::nn::Module {
 public:
  explicit BlockImpl(const BlockOptions& options);
  // x [B, N, C] -> [B, N, C] (a new tensor; x is not modified)
  torch::Tensor forward(const torch::Tensor& x, const RopeTables& rope = {});

  // CPU inference with several threads: the token-wise work in two row-parallel regions and the
  // attention in one head-parallel region, all with single-threaded BLAS inside — 3
  // synchronisations per block instead of one per operator. Same numerics as forward().
  torch::Tensor forward_rows(const torch::Tensor& x, const RopeTables& rope);

  BlockOptions options;
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  Attention attn{nullptr};
  LayerScale ls1{nullptr}, ls2{nullptr};
  Mlp mlp{nullptr};
};
TORCH_MODULE(Block);

}  // namespace flexmap::model::vggt
