#pragma once
// Pyramid fusion (docs/design.md 1.2): VGGT's DPT depth head in feature-only form on the tokens of the
// configured aggregator layers, with the official key layout (`norm`, `projects.{k}`,
// `resize_layers.{k}`, `scratch.layer{k}_rn`, `scratch.refinenet{k}`, `scratch.output_conv1`), so
// that a VGGT checkpoint's `depth_head.*` can initialise it (all but output_conv1, which is
// features -> features here and 256 -> 128 in the checkpoint's depth head).
//
// Level k (tokens of layer L_k): patch tokens -> norm -> [N, 2C0, ph, pw] -> projects.k (1x1) ->
// + pos-embed -> resize_layers.k (x4, x2, x1, /2) -> scratch.layer{k}_rn (3x3, no bias).
// Fusion: refinenet4(l4) -> size of l3 -> refinenet3(., l3) -> size of l2 -> refinenet2(., l2) ->
// size of l1 -> refinenet1(., l1) x2 -> output_conv1 -> bilinear (align_corners) to
// (ph*14/down_ratio, pw*14/down_ratio) -> + pos-embed. The CPU option at_output_size (FusionOptions:
// conv, refine, fuse) moves those last steps to the output size, with the same weights.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/model/fusion/dpt_blocks.h"
#include "flexmap/model/model_options.h"

namespace flexmap::model {

// The `scratch` child of the depth head.
class DptScratchImpl : public torch::nn::Module {
 public:
  DptScratchImpl(const std::vector<int64_t>& in_channels, int64_t features);

  torch::nn::Conv2d layer1_rn{nullptr}, layer2_rn{nullptr}, layer3_rn{nullptr}, layer4_rn{nullptr};
  FeatureFusionBlock refinenet1{nullptr}, refinenet2{nullptr}, refinenet3{nullptr}, refinenet4{nullptr};
  torch::nn::Conv2d output_conv1{nullptr};
};
TORCH_MODULE(DptScratch);

class PyramidFusionImpl : public torch::nn::Module {
 public:
  // dim_in = 2*C0 (the aggregator's token width). Needs exactly 4 levels (options.out_channels).
  PyramidFusionImpl(const FusionOptions& options, int64_t dim_in, int64_t patch_size);

  // layers: the 4 levels' tokens, each [B, S, P, 2C0] (P = patch_start_idx + ph*pw); image_h/w:
  // the input image size. Returns [B, S, C, H', W'] with H' = ph*patch_size/down_ratio.
  torch::Tensor forward(const std::vector<torch::Tensor>& layers, int64_t patch_start_idx, int64_t image_h,
                        int64_t image_w);

  // Output size (H', W') for an image h x w.
  std::vector<int64_t> output_size(int64_t image_h, int64_t image_w) const;

  // Copies `prefix`* of a VGGT state dict (model.pt / .safetensors) into the head. Every key must
  // match except scratch.output_conv1.*, which is skipped when its shape differs (the checkpoint's
  // depth head ends in 256 -> 128). Throws flexmap::Error listing any other problem.
  void load_from_vggt(const std::string& path, const std::string& prefix);

  FusionOptions options;
  int64_t patch_size;
  // Runtime switch (train.activation_checkpointing): the whole fusion's activations are recomputed
  // in backward instead of kept, when a graph is recorded.
  bool activation_checkpointing = false;
  torch::nn::LayerNorm norm{nullptr};
  torch::nn::ModuleList projects, resize_layers;
  DptScratch scratch{nullptr};

 private:
  torch::Tensor run(const std::vector<torch::Tensor>& layers, int64_t patch_start_idx, int64_t image_h,
                    int64_t image_w);
};
TORCH_MODULE(PyramidFusion);

}  // namespace flexmap::model
