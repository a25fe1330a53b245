#pragma once
// One layer of the camera-aware decoder (docs/design.md 1.4), post-norm as MapTR's decoder layers
// ("self_attn, norm, cross_attn, norm, ffn, norm"):
//   x = norm1(x + drop(self_attn(x)))                  self-attention over the N*P queries of a view
//     (decoder.self_attention "decoupled", MapTRv2: x = norm_inter(x + inter_attn over the N
//      instances per point index), then norm1(x + self_attn over the P points of each instance))
//   x = norm2(x + drop(cross_attn(x, c_s, r, F~_s)))   view-adaptive deformable cross-attention
//   x = norm3(x + drop(linear2(drop(relu(linear1(x))))))
// The camera context c_s ([BS, C], already projected) is optional: undefined = ablation "B" off.
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/model_options.h"

namespace flexmap::model {

// Linear on the concatenation [q; c] without materialising it: q [BS or 1, Q, Cq], c [BS, Cc] or
// undefined (then lin sees q only) -> [BS or 1, Q, out]. lin's weight is [out, Cq + Cc], q part first.
torch::Tensor linear_with_camera(torch::nn::LinearImpl& lin, const torch::Tensor& q, const torch::Tensor& camera);

// Multi-head self-attention with nn.MultiheadAttention's keys (`in_proj_weight` [3C, C] rows
// [q|k|v], `in_proj_bias`, `out_proj`) on batch-first tokens. No dropout on the attention
// probabilities (the layer drops the residual branches only): on the CPU a dropout mask over the
// [BS, M, Q, Q] scores costs more than the attention itself. libtorch 2.x: fused SDPA; 1.13: the
// batched-matmul graph, or without a graph on the CPU the per-head core of vggt/attention.h.
class SelfAttentionImpl : public torch::nn::Module {
 public:
  SelfAttentionImpl(int64_t dim, int64_t num_heads);
  torch::Tensor forward(const torch::Tensor& x);  // [BS, Q, C] -> [BS, Q, C]

  int64_t num_heads;
  torch::Tensor in_proj_weight;  // [3C, C]
  torch::Tensor in_proj_bias;    // [3C]
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(SelfAttention);

// View-adaptive deformable cross-attention on one feature map (Deformable DETR's MSDeformAttn with
// one level, plus the per-head temperature of docs/design.md 1.4). Keys: sampling_offsets (F_offset),
// attention_weights (F_weight), temperature (F_tau, camera-aware only), value_proj, output_proj.
class ViewDeformableAttentionImpl : public torch::nn::Module {
 public:
  ViewDeformableAttentionImpl(const DecoderOptions& options, int64_t dim);
  // query [BS, Q, C], camera [BS, C] or undefined, reference [BS, Q, 2] (x, y in [0,1]),
  // features [BS, C, H, W] -> [BS, Q, C]. Sampling location = reference + offset / [W, H].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& camera, const torch::Tensor& reference,
                        const torch::Tensor& features);
  // Per-head temperature tau [BS, M] in [tau_min, tau_max] (camera-aware only).
  torch::Tensor temperature_of(const torch::Tensor& camera);

  DecoderOptions options;
  torch::nn::Linear sampling_offsets{nullptr};   // [q; c] -> [M, K, 2]
  torch::nn::Linear attention_weights{nullptr};  // [q; c] -> [M, K]
  torch::nn::Linear temperature{nullptr};        // c -> [M]
  torch::nn::Linear value_proj{nullptr}, output_proj{nullptr};
};
TORCH_MODULE(ViewDeformableAttention);

class DecoderLayerImpl : public torch::nn::Module {
 public:
  DecoderLayerImpl(const DecoderOptions& options, int64_t dim);
  // query [BS, Q, C], camera [BS, C] or undefined, reference [BS, Q, 2], features [BS, C, H, W]
  // -> [BS, Q, C]
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& camera, const torch::Tensor& reference,
                        const torch::Tensor& features);

  SelfAttention self_attn{nullptr};
  ViewDeformableAttention cross_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};
  // decoder.self_attention "decoupled": attention across instances (inter_attn, norm_inter) before
  // the within-instance self_attn; num_points = P then, 0 for "full".
  SelfAttention inter_attn{nullptr};
  torch::nn::LayerNorm norm_inter{nullptr};
  double dropout;
  int64_t num_points = 0;
};
TORCH_MODULE(DecoderLayer);

}  // namespace flexmap::model
