#include <torch/torch.h>

#include "flexmap/model/layers/attention.h"
#include "support/catch.h"

using namespace flexmap::model;

namespace {

torch::Tensor reference_attention(AttentionImpl& a, const torch::Tensor& x, const RopeTables& rope) {
  // Straight from vggt/layers/attention.py.
  const int64_t b = x.size(0), n = x.size(1), c = x.size(2), h = a.options.num_heads(), d = c / h;
  auto qkv = a.qkv(x).reshape({b, n, 3, h, d}).permute({2, 0, 3, 1, 4});
  auto q = qkv[0], k = qkv[1], v = qkv[2];
  if (a.options.qk_norm()) {
    q = a.q_norm(q);
    k = a.k_norm(k);
  }
  if (rope.defined()) {
    q = apply_rope(q, rope);
    k = apply_rope(k, rope);
  }
  auto attn = torch::softmax(torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(d)), -1);
  return a.proj(torch::matmul(attn, v).transpose(1, 2).reshape({b, n, c}));
}

}  // namespace

TEST_CASE("attention: graph and no-graph paths agree with the reference, chunked or not", "[model][attention]") {
  torch::manual_seed(0);
  const int64_t n = 29;
  for (const bool qk_norm : {false, true}) {
    Attention attn(AttentionOptions(32, 4).qk_norm(qk_norm));
    {
      torch::NoGradGuard ng;
      for (auto& p : attn->parameters()) p.add_(torch::randn_like(p) * 0.1);
    }
    const auto x = torch::randn({3, n, 32});
    const auto rope = make_rope_tables(frame_positions(4, 5, 5), 8, 100.0, torch::kFloat32);
    const auto ref = reference_attention(*attn, x, rope);
    CHECK(torch::allclose(attn(x, rope), ref, 1e-5, 1e-6));
    torch::NoGradGuard no_grad;
    CHECK(torch::allclose(attn(x, rope), ref, 1e-5, 1e-6));
    const int threads = at::get_num_threads();
    at::set_num_threads(2);  // heads in parallel, single-threaded BLAS inside
    CHECK(torch::allclose(attn(x, rope), ref, 1e-5, 1e-6));
    at::set_num_threads(1);  // the serial loop
    CHECK(torch::allclose(attn(x, rope), ref, 1e-5, 1e-6));
    at::set_num_threads(threads);
    attn->options.score_buffer_bytes(7 * n * 4);  // 7-row query chunks
    CHECK(torch::allclose(attn(x, rope), ref, 1e-5, 1e-6));
    CHECK(torch::allclose(attn(x), reference_attention(*attn, x, {}), 1e-5, 1e-6));
  }
}

TEST_CASE("attention keys follow the official names", "[model][attention]") {
  Attention attn(AttentionOptions(16, 2).qk_norm(true));
  const auto params = attn->named_parameters();
  for (const auto* key : {"qkv.weight", "qkv.bias", "q_norm.weight", "q_norm.bias", "k_norm.weight", "k_norm.bias",
                          "proj.weight", "proj.bias"}) {
    CHECK(params.contains(key));
  }
  CHECK(params["q_norm.weight"].sizes() == torch::IntArrayRef({8}));
  CHECK(Attention(AttentionOptions(16, 2))->named_parameters().size() == 4);
}
