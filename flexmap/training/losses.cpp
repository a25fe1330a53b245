#include "flexmap/training/losses.h"

#include "flexmap/core/error.h"
#include "flexmap/training/matcher.h"

namespace flexmap::training {

torch::Tensor sigmoid_focal_loss(const torch::Tensor& x, const torch::Tensor& t, double gamma, double alpha) {
  const auto p = torch::sigmoid(x);
  const auto ce = torch::binary_cross_entropy_with_logits(x, t, {}, {}, at::Reduction::None);
  const auto one_minus_pt = p * (1 - t) + (1 - p) * t;
  return ce * one_minus_pt.pow(gamma) * (alpha * t + (1 - alpha) * (1 - t));
}

torch::Tensor pv_seg_loss(const torch::Tensor& logits, const torch::Tensor& targets, double pos_weight) {
  if (!logits.sizes().equals(targets.sizes())) {
    throw runtime_error("pv_seg loss",
                        "logits " + c10::str(logits.sizes()) + " and targets " + c10::str(targets.sizes()) + " differ");
  }
  const auto x = logits.to(torch::kFloat32);
  const auto pw = torch::full({1}, pos_weight, x.options());
  return torch::binary_cross_entropy_with_logits(x, targets.to(x.options()), {}, pw, at::Reduction::Mean);
}

LossTerms compute_loss(const torch::Tensor& logits_in, const torch::Tensor& points_in,
                       const std::vector<ViewTargets>& targets, const std::vector<std::string>& contexts,
                       const LossOptions& o, const std::vector<double>& bev_range, const StepCounts* step_counts) {
  if (logits_in.dim() != 5 || points_in.dim() != 6 || points_in.size(5) != 2 ||
      !logits_in.sizes().slice(0, 4).equals(points_in.sizes().slice(0, 4)))
    throw runtime_error("loss", "expected logits [L, B, S, N, C] and points [L, B, S, N, P, 2], got " +
                                    c10::str(logits_in.sizes()) + " and " + c10::str(points_in.sizes()));
  if (bev_range.size() != 4 || !(bev_range[2] > bev_range[0]) || !(bev_range[3] > bev_range[1]))
    throw runtime_error("loss", "bev_range must be [x_min, y_min, x_max, y_max] with positive extents");
  const int64_t L = logits_in.size(0), V = logits_in.size(1) * logits_in.size(2), N = logits_in.size(3),
                C = logits_in.size(4), P = points_in.size(4);
  if (static_cast<int64_t>(targets.size()) != V)
    throw runtime_error("loss", std::to_string(targets.size()) + " target views for B*S = " + std::to_string(V));
  if (!contexts.empty() && static_cast<int64_t>(contexts.size()) != V)
    throw runtime_error("loss", std::to_string(contexts.size()) + " contexts for B*S = " + std::to_string(V));
  if (L == 0 || V == 0) throw runtime_error("loss", "no decoder layer or no view");

  const auto device = logits_in.device();
  const auto logits = logits_in.to(torch::kFloat32).reshape({L, V, N, C});     // [L, V, N, C]
  const auto points = points_in.to(torch::kFloat32).reshape({L, V, N, P, 2});  // [L, V, N, P, 2]
  const auto bt = batch_targets(targets, P, device, contexts);
  const auto matches = match_layers(logits, points, bt, o, contexts);  // [L][V]
  const int64_t G = bt.labels.size(1), O = bt.orderings.size(2);

  // Flat indices of the matched pairs, built on the CPU.
  auto cls_target = torch::zeros({L, V, N, C}, torch::kFloat32);  // host: filled here, moved below
  auto ct = cls_target.accessor<float, 4>();
  std::vector<int64_t> flat_pred, flat_gt, group;  // [M] into [L*V*N], [V*G*O], [L*V]
  std::vector<float> inv_norm(V);
  LossTerms terms;
  for (int64_t v = 0; v < V; ++v) terms.num_gt += bt.num_gt[v];
  const bool per_view = o.normalization() == "per_view";
  // batch: over the whole step when this is one rank's share of it.
  const int64_t step_views = step_counts ? step_counts->views : V,
                step_gt = step_counts ? step_counts->num_gt : terms.num_gt;
  for (int64_t v = 0; v < V; ++v) {
    // per_view: 1 / n_v. batch: V / max(1, sum of n_v), so that the mean over views below is the
    // batch's sum divided by its GT count (MapTR's avg_factor).
    inv_norm[v] = per_view ? 1.0f / static_cast<float>(std::max<int64_t>(1, bt.num_gt[v]))
                           : static_cast<float>(step_views) / static_cast<float>(std::max<int64_t>(1, step_gt));
  }
  const auto labels = bt.labels.to(torch::kCPU);
  const auto lab = labels.accessor<int64_t, 2>();
  for (int64_t v = 0; v < V; ++v) {
    for (int64_t l = 0; l < L; ++l) {
      const auto& m = matches[l][v];
      const auto pi = m.pred_idx.accessor<int64_t, 1>(), gi = m.gt_idx.accessor<int64_t, 1>(),
                 oi = m.ordering_idx.accessor<int64_t, 1>();
      for (int64_t k = 0; k < pi.size(0); ++k) {
        ct[l][v][pi[k]][lab[v][gi[k]]] = 1.0f;
        flat_pred.push_back((l * V + v) * N + pi[k]);
        flat_gt.push_back((v * G + gi[k]) * O + oi[k]);
        group.push_back(l * V + v);
      }
    }
  }
  // Copies (autograd keeps the index and norm tensors for backward, after these vectors are gone).
  auto to_device = [&](std::vector<int64_t>& x) {
    return torch::from_blob(x.data(), {static_cast<int64_t>(x.size())}, torch::kInt64).clone().to(device);
  };
  const auto norm = torch::from_blob(inv_norm.data(), {1, V}, torch::kFloat32).clone().to(device);  // [1, V]

  // [L, V] per-(layer, view) terms, already divided by n_v.
  const auto cls =
      sigmoid_focal_loss(logits, cls_target.to(device), o.focal_gamma(), o.focal_alpha()).sum({2, 3}) * norm;
  torch::Tensor pts = torch::zeros({L, V}, logits.options()), dir = pts;
  terms.matched.L = L;
  terms.matched.V = V;
  terms.matched.N = N;
  terms.matched.G = G;
  terms.matched.O = O;
  terms.matched.norm = norm;
  terms.matched.labels = bt.labels;
  if (!flat_pred.empty()) {
    const auto idx_pred = to_device(flat_pred), idx_gt = to_device(flat_gt), idx_group = to_device(group);
    terms.matched.pred = idx_pred;
    terms.matched.gt = idx_gt;
    terms.matched.group = idx_group;
    const auto pred = points.reshape({L * V * N, P, 2}).index_select(0, idx_pred);    // [M, P, 2]
    const auto gt = bt.orderings.reshape({V * G * O, P, 2}).index_select(0, idx_gt);  // [M, P, 2]
    const auto l1 = (pred - gt).abs().sum({1, 2});                                    // [M]
    const auto scale = torch::tensor({bev_range[2] - bev_range[0], bev_range[3] - bev_range[1]},
                                     logits.options());                             // [2] m per unit
    const auto dp = (pred.narrow(1, 1, P - 1) - pred.narrow(1, 0, P - 1)) * scale;  // [M, P-1, 2] m
    const auto dg = (gt.narrow(1, 1, P - 1) - gt.narrow(1, 0, P - 1)) * scale;
    constexpr double eps = 1e-12;
    const auto cos = (dp * dg).sum(2) / ((dp.square().sum(2) + eps) * (dg.square().sum(2) + eps)).sqrt();
    const auto d = (1 - cos).sum(1);  // [M]
    pts = torch::zeros({L * V}, logits.options()).index_add(0, idx_group, l1).view({L, V}) * norm;
    dir = torch::zeros({L * V}, logits.options()).index_add(0, idx_group, d).view({L, V}) * norm;
  }
  terms.total = (o.cls_weight() * cls + o.pts_weight() * pts + o.dir_weight() * dir).sum() / static_cast<double>(V * L);
  auto per_layer = [](const torch::Tensor& x) {
    const auto m = x.detach().mean(1).to(torch::kCPU, torch::kFloat64).contiguous();
    return std::vector<double>(m.data_ptr<double>(), m.data_ptr<double>() + m.numel());
  };
  terms.cls = per_layer(cls);
  terms.pts = per_layer(pts);
  terms.dir = per_layer(dir);
  return terms;
}

}  // namespace flexmap::training
