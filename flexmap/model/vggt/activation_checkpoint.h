#pragma once
// Activation checkpointing for libtorch, which has no torch.utils.checkpoint: a custom autograd
// Function that runs `fn(x)` without recording a graph and, in backward, recomputes it with the
// graph on and back-propagates through the recomputation. The parameters `fn` uses are passed in
// explicitly, so their gradients flow even when x itself needs none (the frozen patch embed's
// output feeding a trainable first block). `fn` must be deterministic (no dropout).
#include <functional>
#include <vector>

#include <torch/torch.h>

namespace flexmap::model::vggt {

using TensorFn = std::function<torch::Tensor(const torch::Tensor&)>;

// y = fn(x); activations inside fn are dropped and recomputed in backward.
torch::Tensor checkpoint(const TensorFn& fn, const torch::Tensor& x, const std::vector<torch::Tensor>& params);

}  // namespace flexmap::model::vggt
