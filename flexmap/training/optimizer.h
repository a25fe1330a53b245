#pragma once
// AdamW with two parameter groups (docs/design.md 1.5) and gradient clipping.
//
// No-decay rule (weight decay 0), applied to each trainable parameter's full name, e.g.
// "decoder.layers.0.norm1.weight":
//   - the tensor has dim <= 1 (biases, LayerNorm / GroupNorm weights, LayerScale gammas), or
//   - its own name or the name of the module holding it (the last two dot-separated components)
//     contains "embed" or "token" (pos_embed, cls_token, register_tokens, camera_token,
//     nn::Embedding tables such as instance_embed.weight), or
//   - the name ends with "norm.weight".
// Matching "embed"/"token" on the last two components only keeps e.g. the weights of the blocks
// under "aggregator.patch_embed." decayed (they are ordinary linear layers). Frozen parameters
// (requires_grad false) are left out entirely.
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/training/train_options.h"

namespace flexmap::training {

bool is_no_decay(const std::string& name, const torch::Tensor& parameter);

struct ParamGroups {
  std::vector<torch::Tensor> decay, no_decay;
  std::vector<std::string> decay_names, no_decay_names;  // same order as the tensors
};

// The trainable parameters of `module` split by is_no_decay, in named_parameters order.
ParamGroups split_parameters(const torch::nn::Module& module);

// torch::optim::AdamW over split_parameters(module): group 0 decays with options.weight_decay(),
// group 1 (no decay) has weight decay 0; both start at lr = options.lr(), betas, eps 1e-8. Either
// group may be empty. Throws flexmap::Error (kConfig) on invalid betas.
std::unique_ptr<torch::optim::AdamW> make_optimizer(const torch::nn::Module& module, const OptimizerOptions& options);

// Global L2 norm of the gradients of `parameters` (those with a gradient) before clipping; when
// max_norm > 0 the gradients are scaled by min(1, max_norm / (norm + 1e-6)) (clip_grad_norm_);
// max_norm 0 only measures. A non-finite norm is returned as is (the caller decides).
double clip_gradients(const std::vector<torch::Tensor>& parameters, double max_norm);

// The same over every parameter of the optimizer's groups.
double clip_gradients(torch::optim::Optimizer& optimizer, double max_norm);

}  // namespace flexmap::training
