#pragma once
// The sin/cos position embedding VGGT's DPT head adds to its feature maps (vggt/heads/utils.py:
// create_uv_grid + position_grid_to_embed, omega_0 = 100): an aspect-aware UV grid spanning the
// image diagonal, embedded per axis as [sin(x om), cos(x om), sin(y om), cos(y om)].
#include <cstdint>

#include <torch/torch.h>

namespace flexmap::model {

// [C, h, w] embedding of an h x w map of an image `image_w` x `image_h`; C must be a multiple of 4.
// The grid is built in the dtype of `options` (as the official code builds it in the feature
// dtype), the sin/cos in float64, the result cast to that dtype, on the device of `options`.
torch::Tensor dpt_pos_embed(int64_t channels, int64_t h, int64_t w, int64_t image_h, int64_t image_w,
                            const torch::TensorOptions& options = torch::kFloat32);

// x [N, C, h, w] + ratio * dpt_pos_embed(...) (the official `_apply_pos_embed`, ratio 0.1).
torch::Tensor add_dpt_pos_embed(const torch::Tensor& x, int64_t image_h, int64_t image_w, double ratio = 0.1);

}  // namespace flexmap::model
