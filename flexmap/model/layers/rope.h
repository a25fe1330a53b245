#pragma once
// 2D rotary position embedding of VGGT (vggt/layers/rope.py, RotaryPositionEmbedding2D), applied to
// q and k after q_norm/k_norm. With head_dim d and h = d/2, the first h channels rotate with the
// token's row y and the last h with its column x. For one half t (width h):
//   inv_freq[i] = base^(-2i/h), i < h/2;  angles = pos * inv_freq;  cos/sin = cat(angles, angles)
//   t' = t * cos + rotate_half(t) * sin,  rotate_half([a, b]) = [-b, a]
// Positions: special tokens (0, 0), patch (row, col) of the grid -> (row + 1, col + 1).
#include <cstdint>

#include <torch/torch.h>

namespace flexmap::model {

// Per-token tables for one token sequence, broadcast over batch and heads. The sign of
// rotate_half is folded into `sin` (its first quarter of each half is negated), so that
//   t' = t * cos + swap_quarters(t) * sin.
struct RopeTables {
  torch::Tensor cos;  // [N, d]
  torch::Tensor sin;  // [N, d]
  bool defined() const { return cos.defined(); }
};

// Token positions of one frame: [num_special + grid_h * grid_w, 2] (y, x), int64, on `device`.
torch::Tensor frame_positions(int64_t num_special, int64_t grid_h, int64_t grid_w,
                              const torch::Device& device = torch::kCPU);

// Tables for positions [N, 2] (y, x) and head_dim d (a multiple of 4), in `dtype`, on the
// positions' device. The angles are computed in float32 as the official code does, then cast.
RopeTables make_rope_tables(const torch::Tensor& positions, int64_t head_dim, double base, torch::Dtype dtype);

// The same tables repeated for `times` consecutive sequences: [times * N, d].
RopeTables repeat_rope_tables(const RopeTables& tables, int64_t times);

// Rotates x [..., N, d] (token_dim = -2) or [..., N, H, d] (token_dim = -3): returns a new tensor.
torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& tables, int64_t token_dim = -2);

}  // namespace flexmap::model
