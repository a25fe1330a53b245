#include "flexmap/model/decoder/decoder_layer.h"

#include <algorithm>
#include <cmath>

#include <torch/version.h>

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/deformable_attention.h"
#include "flexmap/model/layers/attention.h"
#include "flexmap/model/layers/small_matmul.h"

namespace flexmap::model {

namespace {

void xavier_zero_bias(const torch::nn::Linear& lin) {
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(lin->weight);
  lin->bias.zero_();
}

}  // namespace

torch::Tensor linear_with_camera(torch::nn::LinearImpl& lin, const torch::Tensor& q, const torch::Tensor& camera) {
  if (!camera.defined()) return lin.forward(q);
  const int64_t cq = q.size(-1), cc = camera.size(-1);
  const auto& w = lin.weight;  // [out, Cq + Cc]
  if (w.size(1) != cq + cc) {
    throw runtime_error("linear_with_camera", "weight " + c10::str(w.sizes()) + " does not fit query width " +
                                                  std::to_string(cq) + " + camera width " + std::to_string(cc));
  }
  const auto yq = torch::matmul(q, w.narrow(1, 0, cq).t());                 // [BS or 1, Q, out]
  const auto yc = torch::addmm(lin.bias, camera, w.narrow(1, cq, cc).t());  // [BS, out]
  return yq + yc.unsqueeze(1);                                              // [BS, Q, out]
}

// ---- self-attention -------------------------------------------------------------------------

SelfAttentionImpl::SelfAttentionImpl(int64_t dim, int64_t heads) : num_heads(heads) {
  if (heads < 1 || dim % heads != 0) {
    throw config_error("", "model.decoder.num_heads",
                       "must divide the feature width " + std::to_string(dim) + ", got " + std::to_string(heads));
  }
  in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * dim, dim}));
  in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * dim}));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(in_proj_weight);  // as nn.MultiheadAttention._reset_parameters
  xavier_zero_bias(out_proj);                        // out_proj as MapTR's xavier pass over the transformer
}

torch::Tensor SelfAttentionImpl::forward(const torch::Tensor& x) {
  const int64_t bs = x.size(0), n = x.size(1), c = x.size(2), h = num_heads, d = c / h;
  const auto qkv = torch::nn::functional::linear(x, in_proj_weight, in_proj_bias);  // [BS, Q, 3C]
#if TORCH_VERSION_MAJOR >= 2
  const auto parts = qkv.view({bs, n, 3, h, d}).permute({2, 0, 3, 1, 4});  // [3, BS, M, Q, d]
  const auto y = at::scaled_dot_product_attention(parts[0], parts[1], parts[2]).transpose(1, 2).reshape({bs, n, c});
#else
  torch::Tensor y;  // [BS, Q, C]
  // The per-head core pays a few small ops per (sequence, head): worth it for long sequences only
  // (full N*P attention), not for the many short ones of the decoupled variant.
  if (inplace_ok() && qkv.is_cpu() && n >= 256) {
    const auto parts = qkv.view({bs, n, 3, h, d});  // strided [BS, Q, M, d] views of q, k, v
    auto out = torch::empty({bs, n, h, d}, qkv.options());
    multi_head_attention_into(parts.select(2, 0), parts.select(2, 1), parts.select(2, 2), out, int64_t{4} << 20);
    y = out.view({bs, n, c});
  } else {
    const auto parts = qkv.view({bs, n, 3, h, d}).permute({2, 0, 3, 1, 4});  // [3, BS, M, Q, d]
    const auto q = parts[0] * (1.0 / std::sqrt(static_cast<double>(d)));
    const auto attn = torch::softmax(small_matmul(q, parts[1].transpose(-2, -1)), -1);  // [BS, M, Q, Q]
    y = small_matmul(attn, parts[2]).transpose(1, 2).reshape({bs, n, c});
  }
#endif
  return out_proj(y);
}

// ---- view-adaptive deformable cross-attention --------------------------------------------------

ViewDeformableAttentionImpl::ViewDeformableAttentionImpl(const DecoderOptions& opts, int64_t dim) : options(opts) {
  const int64_t m = options.num_heads(), k = options.num_sampling_points();
  if (m < 1 || dim % m != 0) {
    throw config_error("", "model.decoder.num_heads",
                       "must divide the feature width " + std::to_string(dim) + ", got " + std::to_string(m));
  }
  const int64_t in = options.camera_aware() ? 2 * dim : dim;  // [q; c_s] or q
  sampling_offsets = register_module("sampling_offsets", torch::nn::Linear(in, m * k * 2));
  attention_weights = register_module("attention_weights", torch::nn::Linear(in, m * k));
  if (options.camera_aware()) temperature = register_module("temperature", torch::nn::Linear(dim, m));
  value_proj = register_module("value_proj", torch::nn::Linear(dim, dim));
  output_proj = register_module("output_proj", torch::nn::Linear(dim, dim));

  torch::NoGradGuard no_grad;
  // Deformable DETR's MSDeformAttn._reset_parameters: offsets start on a square-normalised circle,
  // one direction per head, point i at radius i+1 (in feature-map pixels); uniform weights.
  sampling_offsets->weight.zero_();
  // host: construction, before the module is moved to its device
  const auto theta = torch::arange(m, torch::kFloat64) * (2.0 * M_PI / static_cast<double>(m));
  auto grid = torch::stack({theta.cos(), theta.sin()}, -1);  // [M, 2]
  grid = grid / std::get<0>(grid.abs().max(-1, true));       // max(|x|, |y|) = 1
  grid = grid.view({m, 1, 2}).repeat({1, k, 1}) *
         torch::arange(1, k + 1, torch::kFloat64).view({1, k, 1});  // host: construction, as above
  sampling_offsets->bias.copy_(grid.reshape({-1}));                 // [M*K*2], (M, K, 2) order
  attention_weights->weight.zero_();
  attention_weights->bias.zero_();
  xavier_zero_bias(value_proj);
  xavier_zero_bias(output_proj);
  if (temperature) {
    // tau starts at 1 (the value of the camera-agnostic variant) for a zero camera context.
    const double span = options.tau_max() - options.tau_min();
    const double s = span > 0 ? std::clamp((1.0 - options.tau_min()) / span, 0.01, 0.99) : 0.5;
    temperature->bias.fill_(std::log(s / (1.0 - s)));
  }
}

torch::Tensor ViewDeformableAttentionImpl::temperature_of(const torch::Tensor& camera) {
  if (!temperature) throw runtime_error("decoder cross_attn", "the temperature needs camera_aware = true");
  return torch::sigmoid(temperature(camera)) * (options.tau_max() - options.tau_min()) + options.tau_min();  // [BS, M]
}

torch::Tensor ViewDeformableAttentionImpl::forward(const torch::Tensor& query, const torch::Tensor& camera,
                                                   const torch::Tensor& reference, const torch::Tensor& features) {
  const int64_t bs = query.size(0), nq = query.size(1), c = query.size(2);
  const int64_t h = features.size(2), w = features.size(3);
  const int64_t m = options.num_heads(), k = options.num_sampling_points();
  if (options.camera_aware() && !camera.defined()) {
    throw runtime_error("decoder cross_attn", "camera_aware = true needs the camera context c_s [BS, C]");
  }
  const auto cam = options.camera_aware() ? camera : torch::Tensor();

  // value = value_proj(F~_s), channel-first for grid_sample.
  const auto value =
      (torch::matmul(value_proj->weight, features.reshape({bs, c, h * w})) + value_proj->bias.view({1, c, 1}))
          .view({bs, c, h, w});  // [BS, C, H, W]

  const auto offsets = linear_with_camera(*sampling_offsets, query, cam).view({bs, nq, m, k, 2});  // pixels
  auto logits = linear_with_camera(*attention_weights, query, cam).view({bs, nq, m, k});
  if (cam.defined()) logits = logits / temperature_of(cam).view({bs, 1, m, 1});
  const auto weights = torch::softmax(logits, -1);  // [BS, Q, M, K]

  const auto normaliser = torch::tensor({static_cast<double>(w), static_cast<double>(h)}, query.options());
  const auto locations = reference.unsqueeze(2).unsqueeze(2) + offsets / normaliser;  // [BS, Q, M, K, 2]
  return output_proj(deformable_attention(value, locations, weights));                // [BS, Q, C]
}

// ---- decoder layer ----------------------------------------------------------------------------

DecoderLayerImpl::DecoderLayerImpl(const DecoderOptions& options, int64_t dim)
    : dropout(options.dropout()), num_points(options.self_attention() == "decoupled" ? options.num_points() : 0) {
  self_attn = register_module("self_attn", SelfAttention(dim, options.num_heads()));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  if (num_points > 0) {
    inter_attn = register_module("inter_attn", SelfAttention(dim, options.num_heads()));
    norm_inter = register_module("norm_inter", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  }
  cross_attn = register_module("cross_attn", ViewDeformableAttention(options, dim));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  linear1 = register_module("linear1", torch::nn::Linear(dim, options.ffn_dims()));
  linear2 = register_module("linear2", torch::nn::Linear(options.ffn_dims(), dim));
  norm3 = register_module("norm3", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(linear1->weight);  // MapTR: xavier over the transformer's matrices
  torch::nn::init::xavier_uniform_(linear2->weight);
}

torch::Tensor DecoderLayerImpl::forward(const torch::Tensor& query, const torch::Tensor& camera,
                                        const torch::Tensor& reference, const torch::Tensor& features) {
  const bool drop = dropout > 0 && is_training();
  auto residual = [&](const torch::Tensor& t) { return drop ? torch::dropout(t, dropout, true) : t; };
  torch::Tensor x;
  if (num_points > 0) {
    // Decoupled (MapTRv2): across the N instances at each point index, then within each instance.
    const int64_t bs = query.size(0), p = num_points, n = query.size(1) / p, c = query.size(2);
    const auto across = query.view({bs, n, p, c}).transpose(1, 2).reshape({bs * p, n, c});  // [BS*P, N, C]
    x = norm_inter(query + residual(inter_attn(across).view({bs, p, n, c}).transpose(1, 2).reshape({bs, n * p, c})));
    x = norm1(x + residual(self_attn(x.view({bs * n, p, c})).view({bs, n * p, c})));  // within [BS*N, P, C]
  } else {
    x = norm1(query + residual(self_attn(query)));  // [BS, Q, C]
  }
  x = norm2(x + residual(cross_attn(x, camera, reference, features)));  // [BS, Q, C]
  auto f = torch::relu(linear1(x));                                     // [BS, Q, F]
  if (drop) f = torch::dropout(f, dropout, true);
  return norm3(x + residual(linear2(f)));  // [BS, Q, C]
}

}  // namespace flexmap::model
