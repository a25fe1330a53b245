#include "flexmap/model/enhancer/enhancer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <ATen/Parallel.h>
#include <ATen/ThreadLocalState.h>
#include <torch/version.h>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/blas.h"
#include "flexmap/core/threading/parallel_chunks.h"
#include "flexmap/model/enhancer/window_partition.h"
#include "flexmap/model/layers/activation_checkpoint.h"
#include "flexmap/model/layers/layers.h"
#include "flexmap/model/layers/small_matmul.h"

namespace flexmap::model {

namespace {

// Frames of a sequence sorted time-major by their (tau, nu) values.
struct FrameGrid {
  int64_t num_streams = 0, num_times = 0;  // V, T
  std::vector<int64_t> times;              // the T distinct tau values, ascending
  std::vector<int64_t> order;              // [T*V]: input frame of grid slot t*V + v
  std::vector<int64_t> slot;               // [S]: grid slot of input frame s
};

std::vector<int64_t> id_values(const torch::Tensor& ids, int64_t frames, const char* name) {
  if (ids.dim() != 1 || ids.size(0) != frames || !c10::isIntegralType(ids.scalar_type(), /*includeBool=*/false)) {
    throw input_error("enhancer", std::string(name) +
                                      " must be an integer tensor [S] with S = " + std::to_string(frames) + ", got " +
                                      std::string(c10::toString(ids.scalar_type())) + " " + c10::str(ids.sizes()));
  }
  const auto cpu = ids.to(torch::kCPU, torch::kLong).contiguous();
  return {cpu.data_ptr<int64_t>(), cpu.data_ptr<int64_t>() + frames};
}

std::vector<int64_t> distinct(std::vector<int64_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

int64_t rank_of(const std::vector<int64_t>& sorted, int64_t value) {
  return std::lower_bound(sorted.begin(), sorted.end(), value) - sorted.begin();
}

FrameGrid frame_grid(const torch::Tensor& stream_ids, const torch::Tensor& time_ids, int64_t frames) {
  const auto nu = id_values(stream_ids, frames, "stream_ids");
  const auto tau = id_values(time_ids, frames, "time_ids");
  const auto streams = distinct(nu);
  FrameGrid g;
  g.times = distinct(tau);
  g.num_streams = static_cast<int64_t>(streams.size());
  g.num_times = static_cast<int64_t>(g.times.size());
  g.order.assign(g.num_streams * g.num_times, -1);
  g.slot.resize(frames);
  for (int64_t s = 0; s < frames; ++s) {
    const int64_t i = rank_of(g.times, tau[s]) * g.num_streams + rank_of(streams, nu[s]);
    if (g.order[i] >= 0) {
      throw input_error("enhancer", "frames " + std::to_string(g.order[i]) + " and " + std::to_string(s) +
                                        " have the same (stream, time) = (" + std::to_string(nu[s]) + ", " +
                                        std::to_string(tau[s]) + "): each pair must occur exactly once");
    }
    g.order[i] = s;
    g.slot[s] = i;
  }
  for (size_t i = 0; i < g.order.size(); ++i) {
    if (g.order[i] >= 0) continue;
    throw input_error("enhancer", "no frame has (stream, time) = (" + std::to_string(streams[i % g.num_streams]) +
                                      ", " + std::to_string(g.times[i / g.num_streams]) + "): the " +
                                      std::to_string(g.num_streams) + " streams x " + std::to_string(g.num_times) +
                                      " times must form a full grid, got " + std::to_string(frames) + " frames");
  }
  return g;
}

torch::Tensor index_tensor(const std::vector<int64_t>& v, const torch::Device& device) {
  return torch::tensor(v, torch::kLong).to(device);
}

// x += y, in place when no graph is recorded (x must be a temporary of the caller).
torch::Tensor add_residual(torch::Tensor x, const torch::Tensor& y) { return inplace_ok() ? x.add_(y) : x + y; }

}  // namespace

// ---- GroupAttention ---------------------------------------------------------------------------

GroupAttentionImpl::GroupAttentionImpl(int64_t dim_, int64_t num_heads_, double dropout_)
    : dim(dim_), num_heads(num_heads_), dropout(dropout_) {
  if (num_heads < 1 || dim % num_heads != 0) {
    throw config_error("", "model.enhancer.num_heads",
                       "must divide the feature width " + std::to_string(dim) + ", got " + std::to_string(num_heads));
  }
  in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * dim, dim}));
  in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * dim}));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(in_proj_weight);
  out_proj->bias.zero_();
}

torch::Tensor GroupAttentionImpl::forward(const torch::Tensor& h, int64_t group_dim, const torch::Tensor& qk_offset,
                                          const torch::Tensor& key_bias) {
  const int64_t b = h.size(0), t = h.size(1), v = h.size(2), m = h.size(3), p = h.size(4), c = h.size(5);
  const int64_t heads = num_heads, d = c / heads;
  auto qkv = linear_tokens(h, in_proj_weight, in_proj_bias);  // [B, T, V, M, P, 3C]
  if (qk_offset.defined()) {
    // (h + e) W^T = h W^T + e W^T on the q and k rows: project the [T, C] offsets only.
    const auto e = torch::mm(qk_offset, in_proj_weight.narrow(0, 0, 2 * c).t());  // [T, 2C]
    const auto e3 = torch::cat({e, torch::zeros({t, c}, e.options())}, 1).view({1, t, 1, 1, 1, 3 * c});
    qkv = add_residual(qkv, e3);
  }
  const bool cross = group_dim == 2;
  const int64_t outer = cross ? t : v, inner = cross ? v : t;  // batch-like frame axis, grouped axis
  const int64_t g = b * outer * m, n = inner * p;
  const auto grouped =
      qkv.view({b, t, v, m, p, 3, heads, d})
          .permute(cross ? std::vector<int64_t>{5, 0, 1, 3, 6, 2, 4, 7} : std::vector<int64_t>{5, 0, 2, 3, 6, 1, 4, 7})
          .contiguous()
          .view({3, g, heads, n, d});  // [3, B*outer*M, heads, inner*P, d]
  torch::Tensor bias;
  if (key_bias.defined()) bias = key_bias.unsqueeze(1).expand({m, inner, p}).reshape({m, n});  // [M, N]
  const auto o = attend(grouped[0], grouped[1], grouped[2], bias);                             // [G, heads, N, d]
  const auto y =
      o.view({b, outer, m, heads, inner, p, d})
          .permute(cross ? std::vector<int64_t>{0, 1, 4, 2, 5, 3, 6} : std::vector<int64_t>{0, 4, 1, 2, 5, 3, 6})
          .reshape({b, t, v, m, p, c});  // [B, T, V, M, P, C]
  return linear_tokens(y, out_proj->weight, out_proj->bias);
}

torch::Tensor GroupAttentionImpl::attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                         const torch::Tensor& key_bias) {
  const int64_t g = q.size(0), heads = q.size(1), n = q.size(2), d = q.size(3);
  const int64_t m = key_bias.defined() ? key_bias.size(0) : 1;
  const double p_drop = is_training() ? dropout : 0.0;
  const auto bias = key_bias.defined() ? key_bias.to(q.scalar_type()).view({1, m, 1, 1, n}) : torch::Tensor();
#if TORCH_VERSION_MAJOR >= 2
  if (q.is_cuda()) {                 // fused kernels; the CPU keeps the path below (same numerics on every version)
    c10::optional<at::Tensor> mask;  // [G, 1, 1, N], broadcast over heads and queries
    if (bias.defined()) mask = bias.expand({g / m, m, 1, 1, n}).reshape({g, 1, 1, n});
    return at::scaled_dot_product_attention(q, k, v, mask, p_drop);
  }
#endif
  const double scale = 1.0 / std::sqrt(static_cast<double>(d));
  const auto kt = k.transpose(-2, -1);  // [G, heads, d, N]
  // With a graph, or with dropout (one draw over the whole scores, so that a checkpointed layer's
  // recomputation draws the same masks as its forward): plain differentiable ops.
  if (!inplace_ok() || p_drop > 0) {
    auto s = small_matmul(q, kt).mul_(scale);  // [G, heads, N, N], a fresh tensor: in place is safe
    // Out of place: an in-place add on a view of s records CopySlices, whose backward (strided
    // scatter) made this attention's backward 20x slower on the CPU (0.7-1.0 s instead of 40 ms
    // for G = 24, N = 150, measured).
    if (bias.defined()) s = (s.view({g / m, m, heads, n, n}) + bias).view({g, heads, n, n});
    s = torch::softmax(s, -1);
    if (p_drop > 0) s = torch::dropout(s, p_drop, /*train=*/true);
    return small_matmul(s, v);  // [G, heads, N, d]
  }
  // Without a graph: units of (groups, query rows) whose scores fit the budget, in parallel over
  // units on the CPU (single-threaded BLAS inside, one region), softmax in place.
  const bool parallel =
      q.is_cpu() && at::get_num_threads() > 1 && !at::in_parallel_region() && threading::ScopedBlasThreads::available();
  const int64_t threads = parallel ? at::get_num_threads() : 1;
  const int64_t elem = static_cast<int64_t>(q.element_size());
  const int64_t budget = std::max<int64_t>(1, score_budget_bytes / threads);
  const int64_t rows = std::clamp<int64_t>(budget / (heads * n * elem), 1, n);
  const int64_t groups =
      rows < n ? 1 : std::clamp<int64_t>(std::min(budget / (heads * n * n * elem), (g + threads - 1) / threads), 1, g);
  const int64_t group_units = (g + groups - 1) / groups, row_units = (n + rows - 1) / rows;
  // The key bias of every group: [G, 1, 1, N] (small).
  const auto group_bias = bias.defined() ? bias.expand({g / m, m, 1, 1, n}).reshape({g, 1, 1, n}) : torch::Tensor();
  auto out = torch::empty_like(q);  // [G, heads, N, d]
  auto unit = [&](int64_t u) {
    const int64_t g0 = (u / row_units) * groups, r0 = (u % row_units) * rows;
    const int64_t gc = std::min(groups, g - g0), rc = std::min(rows, n - r0);
    auto s =
        small_matmul(q.narrow(0, g0, gc).narrow(2, r0, rc), kt.narrow(0, g0, gc)).mul_(scale);  // [gc, heads, rc, N]
    if (group_bias.defined()) s.add_(group_bias.narrow(0, g0, gc));
    torch::_softmax_out(s, s, -1, false);
    if (p_drop > 0) s = torch::dropout(s, p_drop, /*train=*/true);
    out.narrow(0, g0, gc).narrow(2, r0, rc).copy_(small_matmul(s, v.narrow(0, g0, gc)));
  };
  const int64_t units = group_units * row_units;
  if (threads > 1 && units > 1) {
    const threading::ScopedBlasThreads single(1);
    const at::ThreadLocalState state;  // grad mode etc. for the worker threads
    threading::parallel_chunks(units, threads, [&](int64_t u0, int64_t u1, int64_t) {
      const at::ThreadLocalStateGuard tls(state);
      for (int64_t u = u0; u < u1; ++u) unit(u);
    });
  } else {
    for (int64_t u = 0; u < units; ++u) unit(u);
  }
  return out;
}

// ---- EnhancerLayer ----------------------------------------------------------------------------

EnhancerLayerImpl::EnhancerLayerImpl(const EnhancerOptions& o, int64_t dim) {
  const auto norm = torch::nn::LayerNormOptions({dim});
  cross_norm = register_module("cross_norm", torch::nn::LayerNorm(norm));
  cross_attn = register_module("cross_attn", GroupAttention(dim, o.num_heads(), o.dropout()));
  temporal_norm = register_module("temporal_norm", torch::nn::LayerNorm(norm));
  temporal_attn = register_module("temporal_attn", GroupAttention(dim, o.num_heads(), o.dropout()));
  ffn_norm = register_module("ffn_norm", torch::nn::LayerNorm(norm));
  ffn_fc1 = register_module("ffn_fc1", torch::nn::Linear(dim, o.ffn_dims()));
  ffn_fc2 = register_module("ffn_fc2", torch::nn::Linear(o.ffn_dims(), dim));
  ffn_drop = register_module("ffn_drop", torch::nn::Dropout(o.dropout()));
}

torch::Tensor EnhancerLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& qk_offset,
                                         const torch::Tensor& key_bias) {
  auto y = x + cross_attn(cross_norm(x), 2, torch::Tensor(), key_bias);  // a fresh tensor: x stays intact
  y = add_residual(y, temporal_attn(temporal_norm(y), 1, qk_offset, key_bias));
  auto f = linear_tokens(ffn_norm(y), ffn_fc1->weight, ffn_fc1->bias);  // [..., ffn_dims]
  f = inplace_ok() ? torch::gelu_(f) : torch::gelu(f);
  f = linear_tokens(ffn_drop(f), ffn_fc2->weight, ffn_fc2->bias);
  return add_residual(y, ffn_drop(f));
}

// ---- SpatialTemporalEnhancer ------------------------------------------------------------------

SpatialTemporalEnhancerImpl::SpatialTemporalEnhancerImpl(const EnhancerOptions& o, int64_t dim_)
    : options(o), dim(dim_) {
  layers = register_module("layers", torch::nn::ModuleList());
  if (!options.enabled()) return;
  if (options.ffn_dims() < 1) throw config_error("", "model.enhancer.ffn_dims", "must be >= 1");
  if (options.max_time_offset() < 1) throw config_error("", "model.enhancer.max_time_offset", "must be >= 1");
  if (options.window() < 0) throw config_error("", "model.enhancer.window", "must be >= 0 (0 = full attention)");
  for (int64_t i = 0; i < options.num_layers(); ++i) layers->push_back(EnhancerLayer(options, dim));
  time_embed = register_parameter("time_embed", torch::empty({options.max_time_offset(), dim}));
  torch::NoGradGuard no_grad;
  time_embed.normal_(0.0, 0.02).clamp_(-0.04, 0.04);
}

torch::Tensor SpatialTemporalEnhancerImpl::forward(const torch::Tensor& x, const torch::Tensor& stream_ids,
                                                   const torch::Tensor& time_ids) {
  if (x.dim() != 5 || x.size(0) < 1 || x.size(1) < 1 || x.size(2) != dim || x.size(3) < 1 || x.size(4) < 1) {
    throw input_error("enhancer",
                      "features must be [B, S, " + std::to_string(dim) + ", H, W], got " + c10::str(x.sizes()));
  }
  const int64_t b = x.size(0), s = x.size(1), c = dim, h = x.size(3), w = x.size(4);
  const auto frames = frame_grid(stream_ids, time_ids, s);
  if (!options.enabled() || layers->size() == 0) return x;
  const int64_t nv = frames.num_streams, nt = frames.num_times;
  const auto grid = window_grid(h, w, options.window());
  const int64_t m = grid.num_windows(), p = grid.window_tokens();

  // Frames time-major (slot t*V + v), channels last, windowed: one gather, one tiling copy.
  const auto sorted =
      x.permute({0, 1, 3, 4, 2}).index_select(1, index_tensor(frames.order, x.device()));  // [B, S, H, W, C]
  auto state = window_split(sorted, grid).view({b, nt, nv, m, p, c});                      // [B, T, V, M, P, C]

  torch::Tensor key_bias;  // [M, P]: -inf on padded tokens
  if (grid.padded()) {
    key_bias = torch::zeros({m, p}, x.options())
                   .masked_fill_(window_padding_mask(grid).to(x.device()), -std::numeric_limits<double>::infinity());
  }
  std::vector<int64_t> offsets(nt);  // time-offset row per time index: max tau - tau, clamped
  for (int64_t t = 0; t < nt; ++t)
    offsets[t] = std::min(frames.times.back() - frames.times[t], options.max_time_offset() - 1);
  const auto qk_offset = time_embed.index_select(0, index_tensor(offsets, x.device())).to(x.scalar_type());  // [T, C]

  const bool recompute = activation_checkpointing && torch::GradMode::is_enabled();
  for (const auto& module : *layers) {
    const std::shared_ptr<EnhancerLayerImpl> layer = std::dynamic_pointer_cast<EnhancerLayerImpl>(module);
    if (recompute) {
      state = checkpoint([layer](const std::vector<torch::Tensor>& in) { return layer->forward(in[0], in[1], in[2]); },
                         {state, qk_offset, key_bias}, layer->parameters());
    } else {
      state = layer->forward(state, qk_offset, key_bias);
    }
  }

  const auto merged = window_merge(state.view({b, s, m, p, c}), grid);  // [B, S, H, W, C] sorted
  return merged.permute({0, 1, 4, 2, 3}).index_select(1, index_tensor(frames.slot, x.device()));  // [B, S, C, H, W]
}

}  // namespace flexmap::model
