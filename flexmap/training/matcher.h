#pragma once
// Hungarian matching of predictions to GT per (view, decoder layer), MapTR's MapTRAssigner
// (docs/design.md 1.5). cost[n, g] = match_cls_cost * focal[n, g] + match_pts_cost * min_o L1[n, g, o]:
//   focal (MapTR FocalLossCost, eps 1e-12, p = sigmoid(logit)):
//     pos = -alpha (1-p)^gamma log(p + eps), neg = -(1-alpha) p^gamma log(1 - p + eps),
//     focal[n, g] = pos[n, label_g] - neg[n, label_g];
//   L1 (MapTR OrderedPtsL1Cost = torch.cdist(pred.flatten(1), gt.flatten(1), p=1)): the sum of
//     absolute differences over all P x 2 normalised coordinates, minimised over the valid
//     orderings o of GT g; that ordering is the regression target of the pair.
// Costs are computed without grad (inputs detached), in float32 on the inputs' device; the
// assignment runs on the CPU in double.
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/training/targets.h"
#include "flexmap/training/train_options.h"

namespace flexmap::training {

// The matched pairs of one (view, layer), sorted by pred_idx; M = min(N, G). CPU tensors.
struct MatchResult {
  torch::Tensor pred_idx;      // [M] int64 query index
  torch::Tensor gt_idx;        // [M] int64 GT index
  torch::Tensor ordering_idx;  // [M] int64 chosen GT ordering
};

struct MatchCosts {
  torch::Tensor cost;      // [L, V, N, G] float; columns g >= num_gt[v] are padding
  torch::Tensor ordering;  // [L, V, N, G] int64 argmin ordering of the point cost
};

// Batched costs of every (layer, view): logits [L, V, N, C], points [L, V, N, P, 2].
MatchCosts matching_costs(const torch::Tensor& logits, const torch::Tensor& points, const BatchedTargets& targets,
                          const LossOptions& options);

// Costs + Hungarian for every (layer, view): result[l][v]. contexts: [V] names for errors (may be
// empty). Throws flexmap::Error naming the view (and layer) on shape mismatch, a label >= C, or a
// non-finite cost (kRuntime).
std::vector<std::vector<MatchResult>> match_layers(const torch::Tensor& logits, const torch::Tensor& points,
                                                   const BatchedTargets& targets, const LossOptions& options,
                                                   const std::vector<std::string>& contexts);

// The views of one layer: logits [V, N, C], points [V, N, P, 2], targets [V] -> [V].
std::vector<MatchResult> match_views(const torch::Tensor& logits, const torch::Tensor& points,
                                     const std::vector<ViewTargets>& targets, const LossOptions& options,
                                     const std::vector<std::string>& contexts);

// One (view, layer): logits [N, C], points [N, P, 2].
MatchResult match_view(const torch::Tensor& logits, const torch::Tensor& points, const ViewTargets& targets,
                       const LossOptions& options, const std::string& context);

}  // namespace flexmap::training
