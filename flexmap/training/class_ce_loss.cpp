#include "flexmap/training/class_ce_loss.h"

#include "flexmap/core/error.h"

namespace flexmap::training {

torch::Tensor class_ce_loss(const torch::Tensor& logits, const MatchedPairs& m) {
  const int64_t L = m.L, V = m.V, N = m.N, G = m.G, O = m.O;
  if (!logits.defined() || logits.dim() != 5 || logits.size(0) != L || logits.size(1) * logits.size(2) != V ||
      logits.size(3) != N)
    throw runtime_error("class CE loss", "logits must be [" + std::to_string(L) + ", B, S, " + std::to_string(N) +
                                             ", C] with B*S = " + std::to_string(V) + ", got " +
                                             (logits.defined() ? c10::str(logits.sizes()) : "undefined"));
  const auto x = logits.to(torch::kFloat32);
  if (!m.pred.defined()) return x.sum() * 0.0;  // nothing matched: a zero that keeps the graph
  const int64_t C = x.size(4);
  if (!m.labels.defined() || m.labels.numel() != V * G)
    throw runtime_error("class CE loss", "the matched pairs carry no [V, G] labels");
  const auto cls = m.labels.reshape({V * G}).index_select(0, torch::div(m.gt, O, "floor"));  // [M]
  if (cls.numel() > 0 && (cls.max().item<int64_t>() >= C || cls.min().item<int64_t>() < 0))
    throw runtime_error("class CE loss",
                        "a matched GT class lies outside the model's " + std::to_string(C) + " classes");
  const auto logp = torch::log_softmax(x.reshape({L * V * N, C}).index_select(0, m.pred), 1);            // [M, C]
  const auto nll = -logp.gather(1, cls.unsqueeze(1)).squeeze(1);                                         // [M]
  const auto per = torch::zeros({L * V}, x.options()).index_add(0, m.group, nll).view({L, V}) * m.norm;  // [L, V]
  return per.sum() / static_cast<double>(V * L);
}

}  // namespace flexmap::training
