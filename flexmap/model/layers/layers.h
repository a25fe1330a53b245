#pragma once
// Small building blocks of the VGGT / DINOv2 blocks: token-wise linear layers on [B, N, C]
// through one 2D GEMM (`weight` [out, in], `bias` [out], as nn.Linear), LayerScale
// (`ls1/ls2.gamma`) and the exact-GELU MLP (`mlp.fc1/fc2`).
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/tracing.h"

namespace flexmap::model {

// x [..., in] -> [..., out] as one addmm on the flattened tokens (x made contiguous).
torch::Tensor linear_tokens(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias);

// True when the forward may reuse its own temporaries in place and take the CPU fast paths: no
// autograd graph is recorded and no TorchScript trace (model/tracing.h).
inline bool inplace_ok() { return !torch::GradMode::is_enabled() && !tracing(); }

// nn.Linear's keys and numerics without its default initialisation pass (which alone takes
// seconds for VGGT-1B): weights ~ truncated normal(std 0.02), bias 0, or uninitialised under
// SkipInit (a checkpoint overwrites them).
class TokenLinearImpl : public torch::nn::Module {
 public:
  TokenLinearImpl(int64_t in, int64_t out, bool bias = true);
  torch::Tensor forward(const torch::Tensor& x);  // [..., in] -> [..., out]

  torch::Tensor weight;  // [out, in]
  torch::Tensor bias;    // [out]
};
TORCH_MODULE(TokenLinear);

class LayerScaleImpl : public torch::nn::Module {
 public:
  LayerScaleImpl(int64_t dim, double init_value);
  // x * gamma; in place on x when no graph is recorded (x must be a temporary of the caller).
  torch::Tensor forward(torch::Tensor x);

  torch::Tensor gamma;  // [C]
};
TORCH_MODULE(LayerScale);

class MlpImpl : public torch::nn::Module {
 public:
  MlpImpl(int64_t dim, int64_t hidden);
  torch::Tensor forward(const torch::Tensor& x);  // [B, N, C] -> [B, N, C]

  TokenLinear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(Mlp);

// While alive (and `on`), TokenLinear leaves its weights uninitialised: for modules whose weights a
// checkpoint is about to overwrite (saves most of the construction time of VGGT-1B).
class SkipInit {
 public:
  explicit SkipInit(bool on);
  ~SkipInit();
  SkipInit(const SkipInit&) = delete;
  SkipInit& operator=(const SkipInit&) = delete;
  static bool active();

 private:
  bool previous_;
};

}  // namespace flexmap::model
