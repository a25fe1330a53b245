#pragma once
// The training objective (docs/design.md 1.5), per (view v, decoder layer l), after Hungarian matching
// (matcher.h), with n_v = max(1, G_v):
//   L_cls = sum over all N queries and C classes of the sigmoid focal loss (mmdet's
//           py_sigmoid_focal_loss: BCE-with-logits * (alpha t + (1-alpha)(1-t)) * (1 - p_t)^gamma);
//           a matched query's target is one-hot on its GT class, an unmatched query's all zero; / n_v.
//   L_pts = sum over matched queries of the L1 between predicted and target (chosen ordering)
//           normalised points, summed over all P x 2 coordinates (MapTR's PtsL1Loss with
//           avg_factor = #GT); / n_v.
//   L_dir = sum over matched queries and their P-1 segments of 1 - cos(d_pred, d_gt), segment
//           vectors in metres (normalised differences scaled by the bev_range extents), cosine as
//           torch's CosineEmbeddingLoss: dot / sqrt((|a|^2 + 1e-12)(|b|^2 + 1e-12)) (MapTR's
//           PtsDirCosLoss, dir_interval 1); / n_v.
//   total = 1/(V L) sum_{v,l} (cls_weight L_cls + pts_weight L_pts + dir_weight L_dir), V = B*S.
// That is train.loss.normalization = per_view. With `batch` (MapTR's: each term's avg_factor is the
// number of GT elements of the whole batch), every "/ n_v" above becomes "/ max(1, sum_v G_v)" and
// total = 1/L sum_l sum_v (...): a view without GT then weighs its focal sum / the batch's count.
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/training/targets.h"
#include "flexmap/training/train_options.h"

namespace flexmap::training {

// The matched (prediction, GT ordering) pairs of every (layer, view), flat, for auxiliary terms
// that reuse the objective's matching (class_ce_loss.h).
struct MatchedPairs {
  int64_t L = 0, V = 0, N = 0, G = 0, O = 0;  // layers, views (B*S), queries, padded GT and orderings
  torch::Tensor pred;                         // [M] int64 index into L*V*N (layer-major)
  torch::Tensor gt;                           // [M] int64 index into V*G*O
  torch::Tensor group;                        // [M] int64 index into L*V
  torch::Tensor norm;                         // [1, V] float: 1 / max(1, #GT of the view) (per_view) or
                                              // V / max(1, #GT of the batch) (batch)
  torch::Tensor labels;                       // [V, G] int64 class ids of the padded GT (gt / O indexes its flat form)
};

struct LossTerms {
  torch::Tensor total;                // [] float, differentiable
  std::vector<double> cls, pts, dir;  // [L] per decoder layer, mean over views, unweighted (logging)
  int64_t num_gt = 0;                 // GT elements over all views (counted once, not per layer)
  MatchedPairs matched;               // pred / gt / group undefined when no pair matched
};

// The views and GT elements of the whole step when this call sees one rank's share of it
// (multi-process training): `batch` normalisation then divides by the step's GT count, so that
// the ranks' share-weighted losses sum to the loss of the whole step.
struct StepCounts {
  int64_t views = 0, num_gt = 0;
};

// logits [L, B, S, N, C] raw, points [L, B, S, N, P, 2] in [0, 1]; targets and contexts [B*S],
// index b*S + s (contexts may be empty). Computed in float32 on the inputs' device. Throws
// flexmap::Error naming the view on mismatched shapes or a non-finite matching cost.
LossTerms compute_loss(const torch::Tensor& logits, const torch::Tensor& points,
                       const std::vector<ViewTargets>& targets, const std::vector<std::string>& contexts,
                       const LossOptions& options, const std::vector<double>& bev_range,
                       const StepCounts* step_counts = nullptr);

// The auxiliary perspective-view segmentation term (MapTRv2's SimpleLoss): BCE-with-logits with
// pos_weight, mean over every cell of logits [B, S, K, H', W'] against targets of the same shape
// in {0, 1}; the caller weights it by train.loss.pv_seg_weight and adds it to the total.
torch::Tensor pv_seg_loss(const torch::Tensor& logits, const torch::Tensor& targets, double pos_weight);

// Elementwise sigmoid focal loss of logits x against targets t in {0, 1} (same shape).
torch::Tensor sigmoid_focal_loss(const torch::Tensor& x, const torch::Tensor& t, double gamma, double alpha);

}  // namespace flexmap::training
