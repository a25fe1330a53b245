#include "flexmap/model/decoder/prediction_heads.h"

#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::model {

torch::nn::Sequential make_cls_branch(int64_t dim, int64_t num_classes, double cls_prior) {
  if (!(cls_prior > 0 && cls_prior < 1)) {
    throw config_error("", "model.decoder.cls_prior", "must lie in (0, 1), got " + std::to_string(cls_prior));
  }
  namespace nn = torch::nn;
  nn::Sequential branch(nn::Linear(dim, dim), nn::LayerNorm(nn::LayerNormOptions({dim})), nn::ReLU(),
                        nn::Linear(dim, dim), nn::LayerNorm(nn::LayerNormOptions({dim})), nn::ReLU(),
                        nn::Linear(dim, num_classes));
  torch::NoGradGuard no_grad;
  branch[6]->as<nn::Linear>()->bias.fill_(-std::log((1.0 - cls_prior) / cls_prior));
  return branch;
}

torch::nn::Sequential make_reg_branch(int64_t dim, int64_t out) {
  namespace nn = torch::nn;
  return nn::Sequential(nn::Linear(dim, dim), nn::ReLU(), nn::Linear(dim, dim), nn::ReLU(), nn::Linear(dim, out));
}

HeadOutput apply_heads(torch::nn::SequentialImpl& cls_branch, torch::nn::SequentialImpl& reg_branch,
                       const torch::Tensor& hidden) {
  if (hidden.dim() != 4)
    throw runtime_error("prediction heads", "hidden must be [BS, N, P, C], got " + c10::str(hidden.sizes()));
  HeadOutput out;
  out.logits = cls_branch.forward(hidden.mean(2));          // [BS, N, num_classes]
  out.points = torch::sigmoid(reg_branch.forward(hidden));  // [BS, N, P, 2]
  return out;
}

}  // namespace flexmap::model
