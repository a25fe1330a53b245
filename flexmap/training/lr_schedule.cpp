#include "flexmap/training/lr_schedule.h"

#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::training {

double learning_rate(const OptimizerOptions& o, int64_t step, int64_t max_iters, double base_lr) {
  if (step < 0 || max_iters < 1)
    throw runtime_error("lr schedule", "needs step >= 0 and max_iters >= 1, got step " + std::to_string(step) +
                                           ", max_iters " + std::to_string(max_iters));
  const int64_t warmup = o.warmup_iters();
  if (step < warmup) {
    const double r = o.warmup_ratio();
    return base_lr * (r + (1.0 - r) * static_cast<double>(step) / static_cast<double>(warmup));
  }
  if (step >= max_iters) return o.min_lr();
  const double progress = static_cast<double>(step - warmup) / static_cast<double>(max_iters - warmup);
  return o.min_lr() + (base_lr - o.min_lr()) * 0.5 * (1.0 + std::cos(M_PI * progress));
}

double scaled_lr(const OptimizerOptions& o, int64_t frames_per_step) {
  if (frames_per_step < 1)
    throw runtime_error("lr schedule", "frames per step must be >= 1, got " + std::to_string(frames_per_step));
  if (o.reference_batch() == 0) return o.lr();
  return o.lr() * static_cast<double>(frames_per_step) / static_cast<double>(o.reference_batch());
}

void set_learning_rate(torch::optim::Optimizer& optimizer, double lr) {
  for (auto& group : optimizer.param_groups()) group.options().set_lr(lr);
}

}  // namespace flexmap::training
