#pragma once
// Spatial-temporal enhancer (docs/design.md 1.3, ablation switch "A"): refines the PV feature maps of
// the S = V x T frames of a sequence. Each layer is three pre-norm residual blocks:
//   x = x + cross_attn(cross_norm(x))         over the frames with the same time index tau
//   x = x + temporal_attn(temporal_norm(x))   over the frames with the same camera stream nu,
//                                             time-offset embedding added to the q / k inputs
//   x = x + ffn(ffn_norm(x))                  Linear-GELU-Dropout-Linear-Dropout
// Attention is windowed (window_partition.h): a group is one window position across all frames of
// the group (V x window^2 tokens for cross-view); padded tokens are masked as keys. window = 0:
// full attention over the group's V*H*W (or T*H*W) tokens. nu and tau only form the groups and
// index the time-offset embedding; there is no camera identity embedding and no camera parameter.
//
// Initialisation (documented choice): attentions as nn.MultiheadAttention (in_proj_weight
// xavier-uniform, biases 0, out_proj.weight nn.Linear's default), FFN Linear defaults, LayerNorm
// 1 / 0, time_embed truncated normal (std 0.02). Out projections are not zero-initialised.
// Dropout (training mode only): on the attention probabilities and in the FFN (hidden, output).
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/model_options.h"

namespace flexmap::model {

// Multi-head attention over batched frame groups, nn.MultiheadAttention's keys and numerics:
// `in_proj_weight` [3C, C] (rows [q|k|v]), `in_proj_bias` [3C], `out_proj` (Linear C -> C).
class GroupAttentionImpl : public torch::nn::Module {
 public:
  GroupAttentionImpl(int64_t dim, int64_t num_heads, double dropout);

  // h [B, T, V, M, P, C] normalised window tokens (M windows of P tokens per frame).
  // group_dim 2: groups (b, t, m) attend over V*P tokens (cross-view); 1: groups (b, v, m) over
  // T*P tokens (temporal). qk_offset [T, C] (or undefined) is added to the q and k inputs of the
  // frames of time index t. key_bias [M, P] additive key mask (0 / -inf, or undefined).
  // -> [B, T, V, M, P, C]
  torch::Tensor forward(const torch::Tensor& h, int64_t group_dim, const torch::Tensor& qk_offset,
                        const torch::Tensor& key_bias);

  // softmax(q k^T / sqrt(d) + bias) v with q, k, v [G, heads, N, d] and key_bias [M, N] (or
  // undefined), the window index fastest in G (G = R * M) -> [G, heads, N, d]. Without a graph the
  // query rows run in chunks that bound the score buffer by score_budget_bytes; fused SDPA on CUDA
  // (libtorch 2.x).
  torch::Tensor attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                       const torch::Tensor& key_bias);

  int64_t dim, num_heads;
  double dropout;
  int64_t score_budget_bytes = int64_t{256} << 20;  // per no-graph chunk of attention scores
  torch::Tensor in_proj_weight, in_proj_bias;       // [3C, C], [3C]
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(GroupAttention);

class EnhancerLayerImpl : public torch::nn::Module {
 public:
  EnhancerLayerImpl(const EnhancerOptions& options, int64_t dim);

  // x [B, T, V, M, P, C] (frames time-major, windowed), qk_offset [T, C], key_bias [M, P] or
  // undefined -> [B, T, V, M, P, C] (a new tensor; x is not modified).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& qk_offset, const torch::Tensor& key_bias);

  torch::nn::LayerNorm cross_norm{nullptr}, temporal_norm{nullptr}, ffn_norm{nullptr};
  GroupAttention cross_attn{nullptr}, temporal_attn{nullptr};
  torch::nn::Linear ffn_fc1{nullptr}, ffn_fc2{nullptr};
  torch::nn::Dropout ffn_drop{nullptr};
};
TORCH_MODULE(EnhancerLayer);

class SpatialTemporalEnhancerImpl : public torch::nn::Module {
 public:
  SpatialTemporalEnhancerImpl(const EnhancerOptions& options, int64_t dim);  // dim = C

  // x [B, S, C, H, W]; stream_ids [S] (nu of each frame), time_ids [S] (tau), integer tensors.
  // The (nu, tau) pairs must form a full V x T grid (each pair exactly once); frames may come in
  // any order. -> [B, S, C, H, W] (contiguous). Disabled (enabled = false): no parameters and the
  // input is returned as it is (after the same checks).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& stream_ids, const torch::Tensor& time_ids);

  EnhancerOptions options;
  int64_t dim;
  torch::nn::ModuleList layers;  // EnhancerLayer each
  torch::Tensor time_embed;      // [max_time_offset, C], row = max tau of the input - tau (clamped)
  // Runtime switch (train.activation_checkpointing): each layer's activations are recomputed in
  // backward instead of kept, when a graph is recorded.
  bool activation_checkpointing = false;
};
TORCH_MODULE(SpatialTemporalEnhancer);

}  // namespace flexmap::model
