#pragma once
// Training targets of one view (docs/design.md 1.5 and 2): the GT elements of the view as class ids and
// every point ordering the matcher may choose, in normalised view coordinates
// u = (x - x_min) / (x_max - x_min), v = (y - y_min) / (y_max - y_min) over bev_range.
//
// Orderings (MapTR's shift_fixed_num_sampled_points_v2):
//   open polyline: O_e = 2 — ordering 0 = as given, 1 = reversed.
//   closed ring of P points (the first repeated last, so K = P - 1 distinct vertices d_0..d_{K-1}):
//     O_e = 2K — ordering k < K is the distinct vertices rolled right by k (point i = d_{(i - k) mod K}),
//     ordering K + k is the reversed vertices r_i = d_{K-1-i} rolled right by k; each ordering then
//     re-appends its own first point, so every ordering is again a closed P-point ring.
// O = the largest O_e of the view (2 when it has no ring); the unused slots of an element repeat its
// ordering 0 and are marked invalid, so the matcher never chooses them.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::training {

struct ViewTargets {
  torch::Tensor labels;     // [G] int64 class ids
  torch::Tensor orderings;  // [G, O, P, 2] float, normalised
  torch::Tensor valid;      // [G, O] bool: real orderings
  torch::Tensor points_m;   // [G, P, 2] float, metres (ordering 0)

  int64_t num_gt() const { return labels.size(0); }
  int64_t num_points() const { return orderings.size(2); }
};

// Targets of one view on the CPU. Every element must have exactly num_points points (the caller
// resamples), a class >= 0, finite coordinates inside bev_range (up to 1e-6 in normalised units;
// such points are clamped to [0, 1]) and, when closed, its first point repeated last. Violations
// throw flexmap::Error (kInput) prefixed with `context` (sample token + view). An empty view gives
// G = 0 tensors with the trailing dims above (O = 2).
ViewTargets build_view_targets(const std::vector<geometry::ViewElement>& gt, const std::vector<double>& bev_range,
                               int64_t num_points, const std::string& context);

// Several views padded to common sizes for batched cost and loss computation. The elements with
// more than 2 orderings (rings) are also gathered on their own, so the matcher evaluates all
// orderings only for them and orderings 0 and 1 for the rest.
struct BatchedTargets {
  torch::Tensor labels;          // [V, G] int64, padding 0
  torch::Tensor orderings;       // [V, G, O, P, 2] float, padding 0
  torch::Tensor valid;           // [V, G, O] bool, false for padded GT and padded orderings
  std::vector<int64_t> num_gt;   // [V] real G of each view
  torch::Tensor ring_index;      // [V, R] int64: GT index of each ring of the view, padding G
  torch::Tensor ring_orderings;  // [V, R, O, P, 2] float: orderings[v, ring_index[v, r]], padding 0
  torch::Tensor ring_valid;      // [V, R, O] bool, false for padding
};

// Pads `targets` to G = max num_gt, O = max O over the views; tensors on `device`. All views must
// share P = num_points (throws flexmap::Error kInput naming contexts[v] otherwise; contexts may be
// empty, then views are named by index).
BatchedTargets batch_targets(const std::vector<ViewTargets>& targets, int64_t num_points, const torch::Device& device,
                             const std::vector<std::string>& contexts = {});

}  // namespace flexmap::training
