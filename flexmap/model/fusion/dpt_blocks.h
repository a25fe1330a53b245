#pragma once
// The DPT fusion blocks of VGGT's depth head (vggt/heads/dpt_head.py): ResidualConvUnit and
// FeatureFusionBlock (`resConfUnit1/2`, `out_conv`), with the official numerics.
#include <cstdint>
#include <vector>

#include <torch/torch.h>

namespace flexmap::model {

// RCU(x) = relu(x) + conv2(relu(conv1(relu(x)))): the official ReLU is in place and runs on the
// input first, so the skip adds relu(x), not x. conv1/conv2: 3x3, bias.
class ResidualConvUnitImpl : public torch::nn::Module {
 public:
  explicit ResidualConvUnitImpl(int64_t features);
  torch::Tensor forward(const torch::Tensor& x);  // [N, F, h, w] -> same

  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
};
TORCH_MODULE(ResidualConvUnit);

// refinenet(x0, x1) = out_conv(resize(RCU2(x0 + RCU1(x1)))); without residual (refinenet4):
// out_conv(resize(RCU2(x0))). resize: bilinear, align_corners = true, to `size` or x2 when empty.
// resize_first: out_conv(RCU2(resize(x0 + RCU1(x1)))), RCU2 at the target size (CPU presets).
class FeatureFusionBlockImpl : public torch::nn::Module {
 public:
  FeatureFusionBlockImpl(int64_t features, bool has_residual);
  // x0 [N, F, h, w], x1 (same shape or undefined) -> [N, F, size...]
  torch::Tensor forward(const torch::Tensor& x0, const torch::Tensor& x1, std::vector<int64_t> size,
                        bool resize_first = false);

  bool has_residual;
  ResidualConvUnit resConfUnit1{nullptr}, resConfUnit2{nullptr};
  torch::nn::Conv2d out_conv{nullptr};
};
TORCH_MODULE(FeatureFusionBlock);

// Bilinear resize with align_corners = true (the official custom_interpolate).
torch::Tensor resize_bilinear(const torch::Tensor& x, std::vector<int64_t> size);

}  // namespace flexmap::model
