#include "flexmap/model/layers/attention.h"

#include <cmath>

#include <ATen/Parallel.h>
#include <ATen/ThreadLocalState.h>
#include <torch/version.h>

#include "flexmap/core/threading/blas.h"
#include "flexmap/core/threading/parallel_chunks.h"
#include "flexmap/model/layers/layers.h"

namespace flexmap::model {

AttentionImpl::AttentionImpl(const AttentionOptions& opts) : options(opts) {
  const int64_t c = options.dim(), head_dim = c / options.num_heads();
  qkv = register_module("qkv", TokenLinear(c, 3 * c));
  if (options.qk_norm()) {
    q_norm = register_module("q_norm",
                             torch::nn::LayerNorm(torch::nn::LayerNormOptions({head_dim}).eps(options.qk_norm_eps())));
    k_norm = register_module("k_norm",
                             torch::nn::LayerNorm(torch::nn::LayerNormOptions({head_dim}).eps(options.qk_norm_eps())));
  }
  proj = register_module("proj", TokenLinear(c, c));
}

torch::Tensor AttentionImpl::forward(const torch::Tensor& x, const RopeTables& rope) {
  const int64_t b = x.size(0), n = x.size(1);
  const auto qkv_out = qkv(x);  // [B, N, 3C]
  // The per-head CPU core for inference on the CPU; the differentiable ops (fused SDPA on CUDA with
  // libtorch 2.x) otherwise.
  const bool cpu_core = inplace_ok() && qkv_out.is_cpu();
  const auto y = cpu_core ? forward_nograd(qkv_out, b, n, rope) : forward_graph(qkv_out, b, n, rope);
  return proj(y);  // [B, N, C]
}

torch::Tensor AttentionImpl::forward_graph(const torch::Tensor& qkv_out, int64_t b, int64_t n, const RopeTables& rope) {
  const int64_t h = options.num_heads(), d = options.dim() / h;
  const auto parts = qkv_out.view({b, n, 3, h, d}).permute({2, 0, 3, 1, 4});  // [3, B, H, N, d]
  auto q = parts[0], k = parts[1], v = parts[2];
  if (options.qk_norm()) {
    q = q_norm(q);
    k = k_norm(k);
  }
  if (rope.defined()) {
    q = apply_rope(q, rope, -2);
    k = apply_rope(k, rope, -2);
  }
#if TORCH_VERSION_MAJOR >= 2
  if (q.is_cuda()) return at::scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape({b, n, h * d});
#endif
  const double scale = 1.0 / std::sqrt(static_cast<double>(d));
  const auto attn = torch::softmax(torch::matmul(q, k.transpose(-2, -1)) * scale, -1);  // [B, H, N, N]
  return torch::matmul(attn, v).transpose(1, 2).reshape({b, n, h * d});                 // [B, N, C]
}

torch::Tensor AttentionImpl::forward_nograd(const torch::Tensor& qkv_out, int64_t b, int64_t n,
                                            const RopeTables& rope) {
  const int64_t h = options.num_heads(), d = options.dim() / h;
  const auto parts = qkv_out.view({b, n, 3, h, d});
  auto q = parts.select(2, 0), k = parts.select(2, 1);  // [B, N, H, d] strided views
  const auto v = parts.select(2, 2);
  if (options.qk_norm()) {
    q = torch::layer_norm(q, {d}, q_norm->weight, q_norm->bias, options.qk_norm_eps());
    k = torch::layer_norm(k, {d}, k_norm->weight, k_norm->bias, options.qk_norm_eps());
  }
  if (rope.defined()) {
    q = apply_rope(q, rope, -3);
    k = apply_rope(k, rope, -3);
  }
  auto out = torch::empty({b, n, h, d}, qkv_out.options());  // = [B, N, C], heads interleaved
  multi_head_attention_into(q, k, v, out, options.score_buffer_bytes());
  return out.view({b, n, h * d});
}

void multi_head_attention_into(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                               torch::Tensor& out, int64_t score_buffer_bytes) {
  const int64_t b = q.size(0), n = q.size(1), h = q.size(2), d = q.size(3);
  const int64_t elem = static_cast<int64_t>(q.element_size());
  const int64_t chunk = std::max<int64_t>(1, std::min<int64_t>(n, score_buffer_bytes / (n * elem)));
  const double scale = 1.0 / std::sqrt(static_cast<double>(d));
  auto one_head = [&](int64_t i, torch::Tensor& scores) {  // i = sequence * H + head
    const int64_t bi = i / h, hi = i % h;
    auto o = out.select(0, bi).select(1, hi);  // [N, d], row stride C
    attention_into(q.select(0, bi).select(1, hi), k.select(0, bi).select(1, hi), v.select(0, bi).select(1, hi), scale,
                   o, scores, chunk);
  };
  const int threads = at::get_num_threads();
  if (q.is_cpu() && threads > 1 && b * h > 1 && threading::ScopedBlasThreads::available()) {
    threading::ScopedBlasThreads single(1);  // products run inside the parallel region, one thread each
    auto buffers = torch::empty({threads, chunk, n}, q.options());
    const at::ThreadLocalState state;  // grad mode etc. for the worker threads
    threading::parallel_chunks(b * h, threads, [&](int64_t i0, int64_t i1, int64_t t) {
      const at::ThreadLocalStateGuard tls(state);
      auto scores = buffers.select(0, t);
      for (int64_t i = i0; i < i1; ++i) one_head(i, scores);
    });
  } else {
    auto scores = torch::empty({chunk, n}, q.options());
    for (int64_t i = 0; i < b * h; ++i) one_head(i, scores);
  }
}

void attention_into(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, double scale,
                    torch::Tensor& out, torch::Tensor& scores, int64_t chunk_rows) {
  const int64_t nq = q.size(0), nk = k.size(0);
  const auto kt = k.t();  // [d, Nk]
  for (int64_t r0 = 0; r0 < nq; r0 += chunk_rows) {
    const int64_t rows = std::min(chunk_rows, nq - r0);
    auto s = scores.narrow(0, 0, rows).narrow(1, 0, nk);  // [rows, Nk]
    torch::addmm_out(s, s, q.narrow(0, r0, rows), kt, /*beta=*/0, /*alpha=*/scale);
    torch::_softmax_out(s, s, -1, false);
    auto o = out.narrow(0, r0, rows);
    torch::mm_out(o, s, v);
  }
}

}  // namespace flexmap::model
