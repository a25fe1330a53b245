#pragma once
// The per-layer prediction heads of the decoder, MapTR's branches (nn.Sequential key layout):
//   classification  Linear-LN-ReLU-Linear-LN-ReLU-Linear(num_classes)   keys 0, 1, 3, 4, 6
//                   last bias = -log((1 - p) / p), p = cls_prior (focal-loss prior)
//   regression      Linear-ReLU-Linear-ReLU-Linear(2)                    keys 0, 2, 4
#include <cstdint>

#include <torch/torch.h>

namespace flexmap::model {

// [..., C] -> [..., num_classes] logits.
torch::nn::Sequential make_cls_branch(int64_t dim, int64_t num_classes, double cls_prior);

// [..., C] -> [..., out] raw (pre-sigmoid) coordinates.
torch::nn::Sequential make_reg_branch(int64_t dim, int64_t out = 2);

// Applies one layer's heads to its point queries: hidden [BS, N, P, C] -> logits [BS, N, classes]
// (on the mean of the P point queries of each instance) and points [BS, N, P, 2] = sigmoid(reg).
struct HeadOutput {
  torch::Tensor logits;  // [BS, N, num_classes]
  torch::Tensor points;  // [BS, N, P, 2] in [0, 1]
};
HeadOutput apply_heads(torch::nn::SequentialImpl& cls_branch, torch::nn::SequentialImpl& reg_branch,
                       const torch::Tensor& hidden);

}  // namespace flexmap::model
