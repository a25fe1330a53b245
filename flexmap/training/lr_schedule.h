#pragma once
// Learning-rate schedule (docs/design.md 1.5): linear warm-up, then cosine annealing.
//   step < W (W = warmup_iters):  lr(step) = base_lr * (r + (1 - r) * step / W),  r = warmup_ratio
//   W <= step < max_iters:        lr(step) = min_lr + (base_lr - min_lr) * (1 + cos(pi t)) / 2,
//                                 t = (step - W) / (max_iters - W)
//   step >= max_iters:            lr(step) = min_lr
// so lr(0) = r * base_lr, lr(W) = base_lr and the cosine reaches min_lr at max_iters (continuous
// at W; mmcv's CosineAnnealing hook instead runs the cosine from step 0 and scales it during the
// warm-up — the two differ by O(W / max_iters)). min_lr is absolute (not scaled with base_lr).
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/training/train_options.h"

namespace flexmap::training {

// The learning rate at `step` (0-based) of a run of max_iters steps. Throws flexmap::Error
// (kRuntime) when step < 0 or max_iters < 1.
double learning_rate(const OptimizerOptions& options, int64_t step, int64_t max_iters, double base_lr);

// options.lr() * frames_per_step / reference_batch (linear scaling rule); reference_batch 0 -> lr.
// Throws flexmap::Error when frames_per_step < 1.
double scaled_lr(const OptimizerOptions& options, int64_t frames_per_step);

// Sets lr of every parameter group.
void set_learning_rate(torch::optim::Optimizer& optimizer, double lr);

}  // namespace flexmap::training
