#pragma once
// Multi-head self-attention of VGGT / DINOv2 (vggt/layers/attention.py): `qkv` (rows [q|k|v],
// head-major), optional `q_norm`/`k_norm` = LayerNorm(head_dim), optional 2D RoPE on q and k,
// softmax(q k^T / sqrt(d)) v, `proj`.
//
// Without an autograd graph (frozen / inference) the core runs per (sequence, head, query chunk)
// straight on strided views of q, k, v — no [B, H, N, d] copies — with a reused score buffer per
// thread (softmax in place) and writes each head's output into its columns of the [B, N, C]
// result, so the attention products run as plain GEMMs and memory stays bounded for long global
// sequences. Heads run in parallel (one OpenMP region, core/threading/parallel_chunks.h, single-threaded BLAS inside,
// see blas_threads.h). With a graph it uses the ordinary differentiable ops.
#include <cstdint>

#include <torch/torch.h>

#include "flexmap/model/layers/layers.h"
#include "flexmap/model/layers/rope.h"

namespace flexmap::model {

struct AttentionOptions {
  AttentionOptions(int64_t dim, int64_t num_heads) : dim_(dim), num_heads_(num_heads) {}
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, num_heads);
  TORCH_ARG(bool, qk_norm) = false;
  TORCH_ARG(double, qk_norm_eps) = 1e-5;
  // Upper bound of the score buffer of the no-graph path, in bytes.
  TORCH_ARG(int64_t, score_buffer_bytes) = int64_t{16} << 20;
};

class AttentionImpl : public torch::nn::Module {
 public:
  explicit AttentionImpl(const AttentionOptions& options);
  // x [B, N, C], rope tables [N, head_dim] or undefined -> [B, N, C]
  torch::Tensor forward(const torch::Tensor& x, const RopeTables& rope = {});

  AttentionOptions options;
  TokenLinear qkv{nullptr}, proj{nullptr};
  torch::nn::LayerNorm q_norm{nullptr}, k_norm{nullptr};

 private:
  torch::Tensor forward_graph(const torch::Tensor& qkv_out, int64_t b, int64_t n, const RopeTables& rope);
  torch::Tensor forward_nograd(const torch::Tensor& qkv_out, int64_t b, int64_t n, const RopeTables& rope);
};
TORCH_MODULE(Attention);

// Every head of every sequence: q, k, v [B, N, H, d] (views with unit inner stride) -> out
// [B, N, H, d]; scale 1/sqrt(d). Heads in parallel when more than one thread is available.
void multi_head_attention_into(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                               torch::Tensor& out, int64_t score_buffer_bytes);

// softmax(q k^T * scale) v for q, k, v [N, d] views with unit inner stride; writes into out
// [N, d] (unit inner stride), using `scores` (>= rows x Nk floats) as the buffer. No autograd.
void attention_into(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, double scale,
                    torch::Tensor& out, torch::Tensor& scores, int64_t chunk_rows);

}  // namespace flexmap::model
