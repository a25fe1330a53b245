#pragma once
// Options of training (YAML node `train`): schedule, optimiser, objective weights, batching
// (docs/design.md 1.5). Defaults are the paper's.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"
#include "flexmap/data/data_options.h"
#include "flexmap/model/model_options.h"

namespace flexmap::training {

using ConfigWeights = std::map<std::string, double>;  // camera configuration name -> weight

struct OptimizerOptions {
  TORCH_ARG(double, lr) = 2e-4;
  TORCH_ARG(double, weight_decay) = 0.01;
  TORCH_ARG(std::vector<double>, betas) = {0.9, 0.999};
  TORCH_ARG(double, eps) = 1e-8;        // AdamW's epsilon (torch.optim.AdamW's eps)
  TORCH_ARG(double, grad_clip) = 35.0;  // max global grad norm; 0 = off
  TORCH_ARG(int64_t, warmup_iters) = 500;
  TORCH_ARG(double, warmup_ratio) = 1.0 / 3.0;  // lr at step 0 = warmup_ratio * lr
  TORCH_ARG(double, min_lr) = 1e-5;             // end of the cosine
  TORCH_ARG(int64_t, reference_batch) = 0;      // frames per step the lr is stated for; 0 = no scaling

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, lr, weight_decay, betas, eps, grad_clip, warmup_iters, warmup_ratio, min_lr, reference_batch)
    v.check(lr() > 0, "lr", "must be > 0");
    v.check(weight_decay() >= 0, "weight_decay", "must be >= 0");
    v.check(betas().size() == 2, "betas", "must be [beta1, beta2]");
    v.check(eps() > 0, "eps", "must be > 0");
    v.check(grad_clip() >= 0, "grad_clip", "must be >= 0");
    v.check(warmup_iters() >= 0, "warmup_iters", "must be >= 0");
    v.check(min_lr() >= 0 && min_lr() <= lr(), "min_lr", "must lie in [0, lr]");
    v.check(reference_batch() >= 0, "reference_batch", "must be >= 0");
  }
};

struct LossOptions {
  TORCH_ARG(double, cls_weight) = 3.0;
  TORCH_ARG(double, pts_weight) = 4.0;
  TORCH_ARG(double, dir_weight) = 0.05;
  TORCH_ARG(double, focal_gamma) = 2.0;
  TORCH_ARG(double, focal_alpha) = 0.25;
  TORCH_ARG(double, match_cls_cost) = 2.0;  // Hungarian cost weights (MapTR)
  TORCH_ARG(double, match_pts_cost) = 5.0;
  // Auxiliary perspective-view segmentation (MapTRv2; needs model.aux_seg.pv_seg): weight 0 = off,
  // BCE pos_weight, and the width in feature cells of the drawn elements (MapTRv2's pv_thickness).
  TORCH_ARG(double, pv_seg_weight) = 0.0;
  TORCH_ARG(double, pv_seg_pos_weight) = 1.0;
  TORCH_ARG(int64_t, pv_seg_thickness) = 1;
  // Auxiliary softmax cross-entropy over the classes of matched queries (class_ce_loss.h): 0 = off.
  TORCH_ARG(double, class_ce_weight) = 0.0;
  // What each term is divided by (losses.h): per_view = the view's own GT count; batch = the GT
  // count of the whole batch (MapTR). docs/training.md compares the two on the smoke recipe.
  TORCH_ARG(std::string, normalization) = "per_view";

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, cls_weight, pts_weight, dir_weight, focal_gamma, focal_alpha, match_cls_cost, match_pts_cost,
                   pv_seg_weight, pv_seg_pos_weight, pv_seg_thickness, class_ce_weight, normalization)
    v.check(focal_alpha() >= 0 && focal_alpha() <= 1, "focal_alpha", "must lie in [0, 1]");
    v.check(pv_seg_weight() >= 0, "pv_seg_weight", "must be >= 0");
    v.check(pv_seg_pos_weight() > 0, "pv_seg_pos_weight", "must be > 0");
    v.check(pv_seg_thickness() >= 1, "pv_seg_thickness", "must be >= 1");
    v.check(class_ce_weight() >= 0, "class_ce_weight", "must be >= 0");
    check_choice(v, "normalization", normalization(), {"per_view", "batch"});
  }
};

struct TrainOptions {
  TORCH_ARG(int64_t, max_iters) = 1000;
  TORCH_ARG(int64_t, frames_per_batch) = 48;  // frames per device per step (dynamic batching)
  TORCH_ARG(std::vector<std::string>, camera_configs) = {"front", "back", "front_back", "all6"};
  // Relative draw weight by camera configuration name (a configuration not listed weighs 1): a
  // (configuration, T) pair is drawn with probability proportional to its configuration's weight.
  TORCH_ARG(ConfigWeights, camera_config_weights) = {};
  TORCH_ARG(std::vector<int64_t>, num_frames) = {1};  // choices of T per batch
  // The smallest S = V x T of a step: (configuration, T) pairs with fewer frames are not drawn (the
  // paper: S in 2..24, so single-frame steps only where a config asks for them with 1).
  TORCH_ARG(int64_t, min_frames) = 1;
  TORCH_ARG(int64_t, log_interval) = 10;
  TORCH_ARG(int64_t, checkpoint_interval) = 500;
  TORCH_ARG(int64_t, eval_interval) = 0;   // 0 = only at the end
  TORCH_ARG(int64_t, num_workers) = 2;     // data loader threads
  TORCH_ARG(int64_t, max_non_finite) = 5;  // this many non-finite losses in a row abort
  // bf16 autocast on CUDA (an error on the CPU): the frozen geometry transformer; with
  // bf16_trainable also the fusion, enhancer, decoder and heads (the loss stays float32).
  TORCH_ARG(bool, bf16) = false;
  TORCH_ARG(bool, bf16_trainable) = false;
  // Gradient checkpointing of the trained modules (fusion, enhancer and decoder layers): less
  // activation memory for about one more forward of them per step (docs/training.md).
  TORCH_ARG(bool, activation_checkpointing) = false;
  TORCH_ARG(OptimizerOptions, optimizer) = {};
  TORCH_ARG(LossOptions, loss) = {};

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, max_iters, frames_per_batch, camera_configs, camera_config_weights, num_frames, min_frames,
                   log_interval, checkpoint_interval, eval_interval, num_workers, max_non_finite, bf16, bf16_trainable,
                   activation_checkpointing, optimizer, loss)
    v.check(max_iters() >= 1, "max_iters", "must be >= 1");
    v.check(frames_per_batch() >= 1, "frames_per_batch", "must be >= 1");
    v.check(!camera_configs().empty(), "camera_configs", "must name at least one camera configuration");
    for (const auto& [name, w] : camera_config_weights()) {
      const bool listed = std::find(camera_configs().begin(), camera_configs().end(), name) != camera_configs().end();
      v.check(listed, "camera_config_weights", "'" + name + "' is not in train.camera_configs");
      v.check(std::isfinite(w) && w >= 0, "camera_config_weights",
              "the weight of '" + name + "' must be finite and >= 0");
    }
    bool positive = false;
    for (const auto& name : camera_configs()) {
      const auto it = camera_config_weights().find(name);
      positive = positive || it == camera_config_weights().end() || it->second > 0;
    }
    v.check(positive, "camera_config_weights", "at least one configuration must weigh > 0");
    v.check(!num_frames().empty(), "num_frames", "must list at least one T");
    for (const auto t : num_frames()) v.check(t >= 1, "num_frames", "every T must be >= 1");
    v.check(min_frames() >= 1 && min_frames() <= 24, "min_frames", "must lie in [1, 24] (S = V x T never exceeds 24)");
    v.check(log_interval() >= 1, "log_interval", "must be >= 1");
    v.check(checkpoint_interval() >= 0, "checkpoint_interval", "must be >= 0");
    v.check(eval_interval() >= 0, "eval_interval", "must be >= 0");
    v.check(num_workers() >= 0, "num_workers", "must be >= 0");
    v.check(max_non_finite() >= 1, "max_non_finite", "must be >= 1");
    v.check(!bf16_trainable() || bf16(), "bf16_trainable", "needs train.bf16: true");
  }
};

// The sections of an experiment that training reads (the app layer fills it from the root
// options, experiment/experiment_options.h): run.seed and run.device, model, data and train.
struct TrainerOptions {
  int64_t seed = 0;            // run.seed: initial weights and the batch plans
  std::string device = "cpu";  // run.device
  model::ModelOptions model;
  data::DataOptions data;
  TrainOptions train;
};

}  // namespace flexmap::training
