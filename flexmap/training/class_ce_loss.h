#pragma once
// Auxiliary class loss of matched queries (a training-only option, off by default:
// docs/training.md). The objective's sigmoid focal loss (docs/design.md 1.5) scores every class of every
// query independently; once a query's scores sit near the same value for two classes, its gradient
// that separates them is small (the focal factor p^gamma of the wrong class). This term is a softmax
// cross-entropy over the classes of each matched query only, so it trains which class an element
// is without changing how the focal loss calibrates whether there is one.
#include <torch/torch.h>

#include "flexmap/training/losses.h"

namespace flexmap::training {

// logits [L, B, S, N, C] raw; matched: compute_loss's pairs (and GT labels) of the same step. Returns
// 1/(S L) sum_{l, v} 1/max(1, n_v) sum over the pairs of (l, v) of -log softmax(logits)[class]
// (differentiable; 0 when nothing matched).
torch::Tensor class_ce_loss(const torch::Tensor& logits, const MatchedPairs& matched);

}  // namespace flexmap::training
