#pragma once
// Activation checkpointing for libtorch, which has no torch.utils.checkpoint: a custom autograd
// Function that runs `fn(x)` without recording a graph and, in backward, recomputes it with the
// graph on and back-propagates through the recomputation. The parameters `fn` uses are passed in
// explicitly, so their gradients flow even when x itself needs none (the frozen patch embed's
// output feeding a trainable first block). The random state and CUDA autocast of the forward are
// restored for the recomputation, so dropout draws the same masks.
#include <functional>
#include <vector>

#include <torch/torch.h>

namespace flexmap::model {

using TensorFn = std::function<torch::Tensor(const torch::Tensor&)>;

// y = fn(x); activations inside fn are dropped and recomputed in backward (the one-input case of
// the function below).
torch::Tensor checkpoint(const TensorFn& fn, const torch::Tensor& x, const std::vector<torch::Tensor>& params);

// The same for a function of several tensors (some may be undefined: they reach fn undefined). The
// random state of the CPU and of the inputs' CUDA device is saved in forward and restored for the
// recomputation (torch.utils.checkpoint's preserve_rng_state), so dropout inside fn draws the same
// masks twice and the gradients equal those without checkpointing.
using TensorsFn = std::function<torch::Tensor(const std::vector<torch::Tensor>&)>;
torch::Tensor checkpoint(const TensorsFn& fn, const std::vector<torch::Tensor>& inputs,
                         const std::vector<torch::Tensor>& params);

}  // namespace flexmap::model
