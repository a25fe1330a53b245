#pragma once
// Camera-aware deformable decoder (docs/design.md 1.4, ablation switch "B"). Every view (b, s) is
// decoded on its own (batched as B*S views):
//   q[i, j] = instance_embed[i] + point_embed[j]              N*P hierarchical queries [N*P, C]
//   c_s = camera_proj(t_s)                                    [C] (camera-aware only)
//   r_0 = sigmoid(reference([q; c_s]))                        PV reference points (x, y) in [0,1]
//   per layer l: q = layers[l](q, c_s, r_l, F~_s)             decoder_layer.h
//                logits_l, points_l = cls/reg_branches[l](q)  prediction_heads.h
//                r_{l+1} = sigmoid(ref_branches[l]([q; c_s]) + logit(r_l).detach())
// With camera_aware = false there is no c_s anywhere (no camera_proj, no temperature; reference,
// ref_branches and the offset / weight projections see q only, tau = 1).
//
// References r_0 .. r_{L-1} are the sampling references of the L layers; there are L-1
// refinement branches (none after the last layer, whose output nothing would use).
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/decoder/decoder_layer.h"
#include "flexmap/model/model_options.h"

namespace flexmap::model {

struct DecoderOutput {
  torch::Tensor logits;      // [L, B, S, N, num_classes]
  torch::Tensor points;      // [L, B, S, N, P, 2] in [0,1] normalised camera-centric BEV coords (sigmoid)
  torch::Tensor references;  // [L, B, S, N*P, 2] PV reference points of each layer in [0,1] (inspection)
};

class CameraAwareDecoderImpl : public torch::nn::Module {
 public:
  // dim = C (feature channels of the PV map), camera_dim = 2*C0 (camera token width)
  CameraAwareDecoderImpl(const DecoderOptions& options, int64_t dim, int64_t camera_dim);
  // features [B, S, C, H', W'] (enhanced PV features), camera_tokens [B, S, camera_dim] (may be
  // undefined when camera_aware is off: it is ignored then).
  DecoderOutput forward(const torch::Tensor& features, const torch::Tensor& camera_tokens);

  DecoderOptions options;
  int64_t dim, camera_dim;
  torch::nn::Embedding instance_embed{nullptr};  // [N, C]
  torch::nn::Embedding point_embed{nullptr};     // [P, C]
  torch::nn::Linear camera_proj{nullptr};        // camera_dim -> C (camera-aware only)
  torch::nn::Linear reference{nullptr};          // [q; c_s] -> 2
  torch::nn::ModuleList layers, ref_branches, cls_branches, reg_branches;
  // Runtime switch (train.activation_checkpointing): each layer's activations are recomputed in
  // backward instead of kept, when a graph is recorded (dropout draws the same masks again).
  bool activation_checkpointing = false;
};
TORCH_MODULE(CameraAwareDecoder);

}  // namespace flexmap::model
