#include <torch/torch.h>

#include <cmath>
#include <tuple>

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/decoder_layer.h"
#include "flexmap/model/decoder/deformable_attention.h"
#include "support/catch.h"

using namespace flexmap::model;

namespace {

DecoderOptions small_options(bool camera_aware) {
  return DecoderOptions().camera_aware(camera_aware).num_heads(4).num_sampling_points(3).ffn_dims(24).dropout(0.0);
}

void perturb(torch::nn::Module& module, double scale) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) p.add_(torch::randn_like(p) * scale);
}

double max_abs(const torch::Tensor& t) { return t.abs().max().item<double>(); }

}  // namespace

TEST_CASE("linear_with_camera equals a Linear on the explicit concatenation [q; c]", "[model][decoder][layer]") {
  torch::manual_seed(0);
  torch::nn::Linear lin(8 + 5, 6);
  const auto q = torch::randn({3, 7, 8}), c = torch::randn({3, 5});
  const auto ref = lin(torch::cat({q, c.unsqueeze(1).expand({3, 7, 5})}, -1));
  CHECK((linear_with_camera(*lin, q, c) - ref).abs().max().item<double>() <= 1e-5);
  // a query shared by every view broadcasts
  const auto q1 = q.narrow(0, 0, 1);
  const auto ref1 = lin(torch::cat({q1.expand({3, 7, 8}), c.unsqueeze(1).expand({3, 7, 5})}, -1));
  CHECK((linear_with_camera(*lin, q1, c) - ref1).abs().max().item<double>() <= 1e-5);
  torch::nn::Linear plain(8, 6);
  CHECK((linear_with_camera(*plain, q, {}) - plain(q)).abs().max().item<double>() == 0);
  CHECK_THROWS_AS(linear_with_camera(*lin, q, torch::randn({3, 4})), flexmap::Error);
}

TEST_CASE("SelfAttention equals torch::nn::MultiheadAttention with the same weights, with or without a graph",
          "[model][decoder][layer]") {
  torch::manual_seed(1);
  SelfAttention sa(16, 4);
  CHECK(sa->named_parameters().contains("in_proj_weight"));
  CHECK(sa->named_parameters().contains("in_proj_bias"));
  CHECK(sa->named_parameters().contains("out_proj.weight"));
  perturb(*sa, 0.1);
  torch::nn::MultiheadAttention mha(torch::nn::MultiheadAttentionOptions(16, 4));
  {
    torch::NoGradGuard no_grad;
    mha->in_proj_weight.copy_(sa->in_proj_weight);
    mha->in_proj_bias.copy_(sa->in_proj_bias);
    mha->out_proj->weight.copy_(sa->out_proj->weight);
    mha->out_proj->bias.copy_(sa->out_proj->bias);
  }
  const auto x = torch::randn({3, 11, 16});  // [BS, Q, C]
  const auto xt = x.transpose(0, 1);         // [Q, BS, C] for nn.MultiheadAttention
  const auto ref = std::get<0>(mha->forward(xt, xt, xt)).transpose(0, 1);
  CHECK(max_abs(sa(x) - ref) <= 1e-5);
  torch::NoGradGuard no_grad;  // the no-graph CPU core, serial and with heads in parallel
  CHECK(max_abs(sa(x) - ref) <= 1e-5);
  const int threads = at::get_num_threads();
  at::set_num_threads(2);
  CHECK(max_abs(sa(x) - ref) <= 1e-5);
  at::set_num_threads(threads);
  CHECK_THROWS_AS(SelfAttention(18, 4), flexmap::Error);
}

TEST_CASE("deformable cross-attention starts as Deformable DETR: circle of offsets, uniform weights, tau 1",
          "[model][decoder][layer]") {
  ViewDeformableAttention ca(small_options(true), 16);
  const int64_t m = 4, k = 3;
  CHECK(ca->sampling_offsets->weight.abs().max().item<double>() == 0);
  CHECK(ca->attention_weights->weight.abs().max().item<double>() == 0);
  CHECK(ca->attention_weights->bias.abs().max().item<double>() == 0);
  const auto bias = ca->sampling_offsets->bias.view({m, k, 2});
  // head h points along angle 2*pi*h/M (square-normalised), point i at radius i+1
  const double expected[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  double err = 0;
  for (int64_t h = 0; h < m; ++h) {
    for (int64_t i = 0; i < k; ++i) {
      err = std::max(err, std::abs(bias[h][i][0].item<double>() - expected[h][0] * (i + 1)));
      err = std::max(err, std::abs(bias[h][i][1].item<double>() - expected[h][1] * (i + 1)));
    }
  }
  CHECK(err <= 1e-6);
  const auto tau0 = ca->temperature_of(torch::zeros({2, 16}));
  CHECK((tau0 - 1).abs().max().item<double>() <= 1e-5);
  const auto tau = ca->temperature_of(torch::randn({64, 16}) * 100);
  CHECK(tau.min().item<double>() >= 0.5);
  CHECK(tau.max().item<double>() <= 2.0);
  CHECK(tau.max().item<double>() - tau.min().item<double>() > 0.5);  // the camera moves tau
}

TEST_CASE("deformable cross-attention with zero offsets reads the value map at the reference pixel",
          "[model][decoder][layer]") {
  torch::manual_seed(2);
  ViewDeformableAttention ca(small_options(false), 16);
  perturb(*ca, 0.1);
  {
    torch::NoGradGuard no_grad;
    ca->sampling_offsets->weight.zero_();
    ca->sampling_offsets->bias.zero_();
  }
  const int64_t h = 5, w = 9;
  const auto features = torch::randn({2, 16, h, w});
  // references at pixel centres (col x, row y) -> ((x + 0.5) / W, (y + 0.5) / H)
  const std::vector<std::pair<int64_t, int64_t>> pix = {{0, 0}, {8, 4}, {3, 2}};
  auto ref = torch::zeros({2, 3, 2});
  for (size_t i = 0; i < pix.size(); ++i) {
    ref[0][i][0] = (pix[i].first + 0.5) / w;
    ref[0][i][1] = (pix[i].second + 0.5) / h;
    ref[1][i][0] = (pix[i].first + 0.5) / w;
    ref[1][i][1] = (pix[i].second + 0.5) / h;
  }
  const auto query = torch::randn({2, 3, 16});
  const auto out = ca(query, torch::Tensor(), ref, features);  // [2, 3, 16]
  const auto value = torch::conv2d(features, ca->value_proj->weight.view({16, 16, 1, 1}), ca->value_proj->bias);
  double err = 0;
  for (int64_t b = 0; b < 2; ++b) {
    for (size_t i = 0; i < pix.size(); ++i) {
      const auto v = value[b].select(2, pix[i].first).select(1, pix[i].second);  // [C]
      err = std::max(err, max_abs(out[b][i] - ca->output_proj(v)));
    }
  }
  CHECK(err <= 1e-5);
}

TEST_CASE("deformable cross-attention equals the explicit docs/design.md 1.4 formula", "[model][decoder][layer]") {
  torch::manual_seed(3);
  ViewDeformableAttention ca(small_options(true), 16);
  perturb(*ca, 0.2);
  const int64_t bs = 2, nq = 6, m = 4, k = 3, c = 16, h = 4, w = 7;
  const auto query = torch::randn({bs, nq, c}), camera = torch::randn({bs, c});
  const auto reference = torch::rand({bs, nq, 2});
  const auto features = torch::randn({bs, c, h, w});

  const auto joint = torch::cat({query, camera.unsqueeze(1).expand({bs, nq, c})}, -1);  // [q; c_s]
  const auto offsets = ca->sampling_offsets(joint).view({bs, nq, m, k, 2});
  const auto tau = torch::sigmoid(ca->temperature(camera)) * 1.5 + 0.5;  // tau_min 0.5, tau_max 2
  const auto weights = torch::softmax(ca->attention_weights(joint).view({bs, nq, m, k}) / tau.view({bs, 1, m, 1}), -1);
  const auto loc = reference.view({bs, nq, 1, 1, 2}) + offsets / torch::tensor({double(w), double(h)});
  const auto value = torch::conv2d(features, ca->value_proj->weight.view({c, c, 1, 1}), ca->value_proj->bias);
  const auto expected = ca->output_proj(deformable_attention(value, loc, weights));
  CHECK((ca(query, camera, reference, features) - expected).abs().max().item<double>() <= 1e-5);
  // the temperature matters: a different camera changes the output
  CHECK((ca(query, camera * 3, reference, features) - expected).abs().max().item<double>() > 1e-3);
  CHECK_THROWS_AS(ca(query, torch::Tensor(), reference, features), flexmap::Error);
}

TEST_CASE("decoder layer is post-norm self-attn, cross-attn, FFN and its parameters follow camera_aware",
          "[model][decoder][layer]") {
  torch::manual_seed(4);
  DecoderLayer layer(small_options(true), 16);
  perturb(*layer, 0.05);
  layer->eval();
  const auto query = torch::randn({2, 6, 16}), camera = torch::randn({2, 16});
  const auto reference = torch::rand({2, 6, 2});
  const auto features = torch::randn({2, 16, 4, 5});
  auto x = layer->norm1(query + layer->self_attn(query));
  x = layer->norm2(x + layer->cross_attn(x, camera, reference, features));
  x = layer->norm3(x + layer->linear2(torch::relu(layer->linear1(x))));
  CHECK((layer(query, camera, reference, features) - x).abs().max().item<double>() <= 1e-5);

  const auto aware = layer->named_parameters();
  const auto blind = DecoderLayer(small_options(false), 16)->named_parameters();
  CHECK(aware.contains("cross_attn.temperature.weight"));
  CHECK_FALSE(blind.contains("cross_attn.temperature.weight"));
  CHECK(aware["cross_attn.sampling_offsets.weight"].sizes() == torch::IntArrayRef({24, 32}));
  CHECK(blind["cross_attn.sampling_offsets.weight"].sizes() == torch::IntArrayRef({24, 16}));
  CHECK(aware["cross_attn.attention_weights.weight"].sizes() == torch::IntArrayRef({12, 32}));
  CHECK(blind["cross_attn.attention_weights.weight"].sizes() == torch::IntArrayRef({12, 16}));
  CHECK(aware.size() == blind.size() + 2);

  // dropout acts in training mode only
  DecoderLayer noisy(small_options(true).dropout(0.5), 16);
  noisy->eval();
  const auto a = noisy(query, camera, reference, features);
  CHECK((noisy(query, camera, reference, features) - a).abs().max().item<double>() == 0);
  noisy->train();
  CHECK((noisy(query, camera, reference, features) - a).abs().max().item<double>() > 1e-3);
}
