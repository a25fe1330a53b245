#include "flexmap/training/matcher.h"

#include <cmath>
#include <limits>

#include "flexmap/core/error.h"
#include "flexmap/training/hungarian.h"

namespace flexmap::training {

namespace {

std::string view_name(const std::vector<std::string>& contexts, int64_t v) {
  return v < static_cast<int64_t>(contexts.size()) ? contexts[v] : "view " + std::to_string(v);
}

void check_shapes(const torch::Tensor& logits, const torch::Tensor& points, const BatchedTargets& t) {
  if (logits.dim() != 4 || points.dim() != 5 || points.size(4) != 2 ||
      !logits.sizes().slice(0, 3).equals(points.sizes().slice(0, 3)))
    throw runtime_error("matcher", "expected logits [L, V, N, C] and points [L, V, N, P, 2], got " +
                                       c10::str(logits.sizes()) + " and " + c10::str(points.sizes()));
  if (logits.size(1) != static_cast<int64_t>(t.num_gt.size()) || t.orderings.size(3) != points.size(3))
    throw runtime_error("matcher", "targets for " + std::to_string(t.num_gt.size()) +
                                       " views with P = " + std::to_string(t.orderings.size(3)) + ", predictions " +
                                       c10::str(points.sizes()));
}

// host: the Hungarian solver's results (read on the CPU by the loss).
torch::Tensor to_tensor(std::vector<int64_t>& values) {
  if (values.empty()) return torch::empty({0}, torch::kInt64);  // host: as above
  return torch::from_blob(values.data(), {static_cast<int64_t>(values.size())}, torch::kInt64)
      .clone();  // host: as above
}

}  // namespace

MatchCosts matching_costs(const torch::Tensor& logits_in, const torch::Tensor& points_in, const BatchedTargets& t,
                          const LossOptions& o) {
  torch::NoGradGuard no_grad;
  check_shapes(logits_in, points_in, t);
  const auto logits = logits_in.detach().to(torch::kFloat32);  // [L, V, N, C]
  const auto points = points_in.detach().to(torch::kFloat32);  // [L, V, N, P, 2]
  const int64_t L = logits.size(0), V = logits.size(1), N = logits.size(2), P = points.size(3);
  const int64_t G = t.labels.size(1), O = t.orderings.size(2);
  if (G == 0) {
    const auto opts = logits.options();
    return {torch::zeros({L, V, N, 0}, opts), torch::zeros({L, V, N, 0}, opts.dtype(torch::kInt64))};
  }
  constexpr double eps = 1e-12;
  const double alpha = o.focal_alpha(), gamma = o.focal_gamma();
  const auto p = torch::sigmoid(logits);
  const auto neg = -(1 - p + eps).log() * (1 - alpha) * p.pow(gamma);
  const auto pos = -(p + eps).log() * alpha * (1 - p).pow(gamma);
  const auto label_idx = t.labels.view({1, V, 1, G}).expand({L, V, N, G});
  const auto cls_cost = (pos - neg).gather(3, label_idx);  // [L, V, N, G]

  // One batched cdist per view: all layers' queries against orderings 0 and 1 of every GT, then
  // against all orderings of the rings only (ring columns overwritten).
  const auto inf = std::numeric_limits<float>::infinity();
  const auto pred = points.reshape({L, V, N, P * 2}).transpose(0, 1).reshape({V, L * N, P * 2});
  const auto gt = t.orderings.narrow(2, 0, 2).reshape({V, G * 2, P * 2});
  const auto l1 = torch::cdist(pred, gt, 1.0)
                      .view({V, L, N, G, 2})
                      .transpose(0, 1)
                      .masked_fill(t.valid.narrow(2, 0, 2).view({1, V, 1, G, 2}).logical_not(), inf);
  auto best = l1.min(4);  // [L, V, N, G]
  auto pts_cost = std::get<0>(best);
  auto ordering = std::get<1>(best);
  const int64_t R = t.ring_index.size(1);
  if (R > 0) {
    const auto ring = torch::cdist(pred, t.ring_orderings.reshape({V, R * O, P * 2}), 1.0)
                          .view({V, L, N, R, O})
                          .transpose(0, 1)
                          .masked_fill(t.ring_valid.view({1, V, 1, R, O}).logical_not(), inf);
    const auto ring_best = ring.min(4);  // [L, V, N, R]
    // Padded rings point at the extra column G, dropped afterwards.
    const auto column = t.ring_index.view({1, V, 1, R}).expand({L, V, N, R});
    auto widen = [&](const torch::Tensor& x) { return torch::cat({x, x.narrow(3, 0, 1)}, 3); };
    pts_cost = widen(pts_cost).scatter(3, column, std::get<0>(ring_best)).narrow(3, 0, G);
    ordering = widen(ordering).scatter(3, column, std::get<1>(ring_best)).narrow(3, 0, G);
  }
  return {o.match_cls_cost() * cls_cost + o.match_pts_cost() * pts_cost, ordering};
}

std::vector<std::vector<MatchResult>> match_layers(const torch::Tensor& logits, const torch::Tensor& points,
                                                   const BatchedTargets& t, const LossOptions& o,
                                                   const std::vector<std::string>& contexts) {
  check_shapes(logits, points, t);
  const int64_t L = logits.size(0), V = logits.size(1), N = logits.size(2), C = logits.size(3);
  const auto labels = t.labels.to(torch::kCPU);
  const auto lab = labels.accessor<int64_t, 2>();
  for (int64_t v = 0; v < V; ++v)
    for (int64_t g = 0; g < t.num_gt[v]; ++g)
      if (lab[v][g] >= C)
        throw input_error(view_name(contexts, v), "GT element " + std::to_string(g) + " has class " +
                                                      std::to_string(lab[v][g]) + ", the model predicts " +
                                                      std::to_string(C) + " classes");
  const auto costs = matching_costs(logits, points, t, o);
  const auto cost = costs.cost.to(torch::kCPU, torch::kFloat64).contiguous();
  const auto ordering = costs.ordering.to(torch::kCPU).contiguous();
  const int64_t G = cost.size(3);
  const double* c = cost.data_ptr<double>();
  const int64_t* ord = ordering.data_ptr<int64_t>();

  std::vector<std::vector<MatchResult>> result(L, std::vector<MatchResult>(V));
  std::vector<double> matrix;
  for (int64_t l = 0; l < L; ++l) {
    for (int64_t v = 0; v < V; ++v) {
      const int64_t g_v = t.num_gt[v];
      const int64_t base = (l * V + v) * N * G;  // [N, G] block of (l, v)
      matrix.resize(N * g_v);
      for (int64_t n = 0; n < N; ++n)
        for (int64_t g = 0; g < g_v; ++g) {
          const double x = c[base + n * G + g];
          if (!std::isfinite(x))
            throw runtime_error(view_name(contexts, v), "non-finite matching cost at decoder layer " +
                                                            std::to_string(l) + ", query " + std::to_string(n) +
                                                            ", GT " + std::to_string(g) + " (non-finite prediction?)");
          matrix[n * g_v + g] = x;
        }
      const auto assigned = linear_sum_assignment(matrix, N, g_v, view_name(contexts, v));
      std::vector<int64_t> pred_idx, gt_idx, ord_idx;
      for (int64_t n = 0; n < N; ++n) {
        if (assigned[n] < 0) continue;
        pred_idx.push_back(n);
        gt_idx.push_back(assigned[n]);
        ord_idx.push_back(ord[base + n * G + assigned[n]]);
      }
      result[l][v] = {to_tensor(pred_idx), to_tensor(gt_idx), to_tensor(ord_idx)};
    }
  }
  return result;
}

std::vector<MatchResult> match_views(const torch::Tensor& logits, const torch::Tensor& points,
                                     const std::vector<ViewTargets>& targets, const LossOptions& o,
                                     const std::vector<std::string>& contexts) {
  if (logits.dim() != 3 || points.dim() != 4)
    throw runtime_error("matcher", "expected logits [V, N, C] and points [V, N, P, 2], got " +
                                       c10::str(logits.sizes()) + " and " + c10::str(points.sizes()));
  if (static_cast<int64_t>(targets.size()) != logits.size(0))
    throw runtime_error("matcher", std::to_string(targets.size()) + " target views for " +
                                       std::to_string(logits.size(0)) + " predicted views");
  const auto batched = batch_targets(targets, points.size(2), points.device(), contexts);
  return match_layers(logits.unsqueeze(0), points.unsqueeze(0), batched, o, contexts)[0];
}

MatchResult match_view(const torch::Tensor& logits, const torch::Tensor& points, const ViewTargets& targets,
                       const LossOptions& o, const std::string& context) {
  if (logits.dim() != 2 || points.dim() != 3)
    throw runtime_error(context, "matcher: expected logits [N, C] and points [N, P, 2], got " +
                                     c10::str(logits.sizes()) + " and " + c10::str(points.sizes()));
  return match_views(logits.unsqueeze(0), points.unsqueeze(0), {targets}, o, {context})[0];
}

}  // namespace flexmap::training
