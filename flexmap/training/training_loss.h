#pragma once
// The loss of one training step exactly as the trainer computes it: the objective of
// docs/design.md 1.5 (compute_loss) plus, when train.loss.pv_seg_weight > 0, the weighted auxiliary
// perspective-view segmentation term (pv_seg_targets.h) and, when train.loss.class_ce_weight > 0,
// the weighted class cross-entropy of matched queries (class_ce_loss.h); and the loader options of
// a run (P, bev_range, pv_seg targets sized to the model's feature map).
//
// Every term is reported by name in one map (LossDict), which train_log.jsonl, the console line
// and the loss curve read without knowing the terms: a new term is one entry here.
#include <cstdint>
#include <map>
#include <string>

#include "flexmap/model/flexmap.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/losses.h"
#include "flexmap/training/train_options.h"

namespace flexmap::training {

// Term name -> value (unweighted, logging). The last decoder layer's terms are "cls", "pts",
// "dir"; earlier layers' carry the layer as a prefix ("d0.cls", "d1.pts", ...); auxiliary terms
// have their own names ("pv_seg", "class_ce"). The weighted total is StepLoss::total.
using LossDict = std::map<std::string, double>;

// True for the names the console line shows (the last layer's and the auxiliary terms).
bool is_headline_term(const std::string& name);

struct StepLoss {
  torch::Tensor total;  // [] the objective + pv_seg_weight * pv_seg + class_ce_weight * class_ce (differentiable)
  LossDict terms;
  int64_t num_gt = 0;  // GT elements over all views
};

// out: the model's training-mode output (logits and points fp32); batch: its batch (one rank's
// share of the step when step_counts is given: losses.h). Throws flexmap::Error when pv_seg is on
// but the output or the batch lacks it.
StepLoss training_loss(const model::FlexMapOutput& out, const TrainBatch& batch, const TrainerOptions& options,
                       const StepCounts* step_counts = nullptr);

// num_workers is left at its default: the caller sets it.
LoaderSettings loader_options(const TrainerOptions& options, const model::FlexMapImpl& model);

}  // namespace flexmap::training
