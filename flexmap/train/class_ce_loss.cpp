#include "flexmap/train/class_ce_loss.h"

#include "flexmap/core/error.h"

namespace flexmap::train {

torch::Tensor class_ce_loss(const torch::Tensor& logits, const MatchedPairs& m, const std::vector<ViewTargets>& targets) {
  const int64_t L = m.L, V = m.V, N = m.N, G = m.G, O = m.O;
  if (!logits.defined() || logits.dim() != 5 || logits.size(0) != L || logits.size(1) * logits.size(2) != V ||
      logits.size(3) != N)
    throw runtime_error("class CE loss", "logits must be [" + std::to_string(L) + ", B, S, " + std::to_string(N) +
                                             ", C] with B*S = " + std::to_string(V) + ", got " +
                                             (logits.defined() ? c10::str(logits.sizes()) : "undefined"));
  if (static_cast<int64_t>(targets.size()) != V)
    throw runtime_error("class CE loss", std::to_string(targets.size()) + " target views for B*S = " + std::to_string(V));
  const auto x = logits.to(torch::kFloat32);
  if (!m.pred.defined()) return x.sum() * 0.0;  // nothing matched: a zero that keeps the graph
  const int64_t C = x.size(4);
  auto labels = torch::zeros({V * G}, torch::kInt64);  // [V*G], the layout of MatchedPairs::gt / O
  for (int64_t v = 0; v < V; ++v) {
    const auto& t = targets[static_cast<size_t>(v)];
    if (t.num_gt() > 0) labels.narrow(0, v * G, t.num_gt()).copy_(t.labels);
  }
  const auto device = x.device();
  const auto cls = labels.to(device).index_select(0, torch::div(m.gt, O, "floor"));  // [M]
  if (cls.numel() > 0 && (cls.max().item<int64_t>() >= C || cls.min().item<int64_t>() < 0))
    throw runtime_error("class CE loss", "a matched GT class lies outside the model's " + std::to_string(C) + " classes");
  const auto logp = torch::log_softmax(x.reshape({L * V * N, C}).index_select(0, m.pred), 1);  // [M, C]
  const auto nll = -logp.gather(1, cls.unsqueeze(1)).squeeze(1);                               // [M]
  const auto per = torch::zeros({L * V}, x.options()).index_add(0, m.group, nll).view({L, V}) * m.norm;  // [L, V]
  return per.sum() / static_cast<double>(V * L);
}

}  // namespace flexmap::train
