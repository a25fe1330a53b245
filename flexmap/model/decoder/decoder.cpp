#include "flexmap/model/decoder/decoder.h"

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/prediction_heads.h"
#include "flexmap/model/layers/activation_checkpoint.h"

namespace flexmap::model {

CameraAwareDecoderImpl::CameraAwareDecoderImpl(const DecoderOptions& opts, int64_t dim_, int64_t camera_dim_)
    : options(opts), dim(dim_), camera_dim(camera_dim_) {
  if (dim < 1 || options.num_heads() < 1 || dim % options.num_heads() != 0) {
    throw config_error(
        "", "model.decoder.num_heads",
        "must divide the feature width " + std::to_string(dim) + ", got " + std::to_string(options.num_heads()));
  }
  if (options.camera_aware() && camera_dim < 1) {
    throw config_error("", "model.decoder.camera_aware",
                       "needs camera tokens of width >= 1, got " + std::to_string(camera_dim));
  }
  const int64_t n = options.num_instances(), p = options.num_points(), l = options.num_layers();
  const int64_t in = options.camera_aware() ? 2 * dim : dim;  // [q; c_s] or q
  instance_embed = register_module("instance_embed", torch::nn::Embedding(n, dim));
  point_embed = register_module("point_embed", torch::nn::Embedding(p, dim));
  if (options.camera_aware()) camera_proj = register_module("camera_proj", torch::nn::Linear(camera_dim, dim));
  reference = register_module("reference", torch::nn::Linear(in, 2));
  for (int64_t i = 0; i < l; ++i) {
    layers->push_back(DecoderLayer(options, dim));
    if (i + 1 < l) {  // the last layer's output feeds no further layer: no refinement after it
      torch::nn::Linear refine(in, 2);
      {
        torch::NoGradGuard no_grad;  // refinement starts as the identity
        refine->weight.zero_();
        refine->bias.zero_();
      }
      ref_branches->push_back(refine);
    }
    cls_branches->push_back(make_cls_branch(dim, options.num_classes(), options.cls_prior()));
    reg_branches->push_back(make_reg_branch(dim, 2));
  }
  register_module("layers", layers);
  register_module("ref_branches", ref_branches);
  register_module("cls_branches", cls_branches);
  register_module("reg_branches", reg_branches);
}

DecoderOutput CameraAwareDecoderImpl::forward(const torch::Tensor& features, const torch::Tensor& camera_tokens) {
  if (!features.defined() || features.dim() != 5 || features.size(2) != dim) {
    throw input_error("decoder", "features must be [B, S, " + std::to_string(dim) + ", H', W'], got " +
                                     (features.defined() ? c10::str(features.sizes()) : std::string("undefined")));
  }
  const int64_t b = features.size(0), s = features.size(1), h = features.size(3), w = features.size(4);
  const int64_t bs = b * s, n = options.num_instances(), p = options.num_points(), nq = n * p;
  torch::Tensor cam;  // c_s [BS, C]
  if (options.camera_aware()) {
    if (!camera_tokens.defined() || camera_tokens.dim() != 3 || camera_tokens.size(0) != b ||
        camera_tokens.size(1) != s || camera_tokens.size(2) != camera_dim) {
      throw input_error("decoder",
                        "camera_tokens must be [" + std::to_string(b) + ", " + std::to_string(s) + ", " +
                            std::to_string(camera_dim) + "], got " +
                            (camera_tokens.defined() ? c10::str(camera_tokens.sizes()) : std::string("undefined")));
    }
    cam = camera_proj(camera_tokens.reshape({bs, camera_dim}));
  }
  const auto feats = features.reshape({bs, dim, h, w});  // [BS, C, H', W']

  const auto q0 = (instance_embed->weight.unsqueeze(1) + point_embed->weight.unsqueeze(0)).view({1, nq, dim});
  auto r = torch::sigmoid(linear_with_camera(*reference, q0, cam)).expand({bs, nq, 2});  // [BS, N*P, 2]
  auto x = q0.expand({bs, nq, dim});                                                     // [BS, N*P, C]

  std::vector<torch::Tensor> logits, points, refs{r};
  const bool recompute = activation_checkpointing && torch::GradMode::is_enabled();
  for (int64_t l = 0; l < options.num_layers(); ++l) {
    const std::shared_ptr<DecoderLayerImpl> layer = layers->ptr<DecoderLayerImpl>(l);
    if (recompute) {
      x = checkpoint(
          [layer](const std::vector<torch::Tensor>& in) { return layer->forward(in[0], in[1], in[2], in[3]); },
          {x, cam, r, feats}, layer->parameters());
    } else {
      x = layer->forward(x, cam, r, feats);
    }
    const auto heads = apply_heads(*cls_branches->ptr<torch::nn::SequentialImpl>(l),
                                   *reg_branches->ptr<torch::nn::SequentialImpl>(l), x.view({bs, n, p, dim}));
    logits.push_back(heads.logits.view({b, s, n, -1}));    // [B, S, N, classes]
    points.push_back(heads.points.view({b, s, n, p, 2}));  // [B, S, N, P, 2]
    if (l + 1 == options.num_layers()) break;
    const auto delta = linear_with_camera(*ref_branches->ptr<torch::nn::LinearImpl>(l), x, cam);
    r = torch::sigmoid(delta + torch::logit(r, 1e-5).detach());  // [BS, N*P, 2]
    refs.push_back(r);
  }
  DecoderOutput out;
  out.logits = torch::stack(logits);                            // [L, B, S, N, classes]
  out.points = torch::stack(points);                            // [L, B, S, N, P, 2]
  out.references = torch::stack(refs).view({-1, b, s, nq, 2});  // [L, B, S, N*P, 2]
  return out;
}

}  // namespace flexmap::model
