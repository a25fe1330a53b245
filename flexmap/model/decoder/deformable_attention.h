#pragma once
// Multi-head deformable sampling (Deformable DETR's MSDeformAttn core, one feature level), as its
// PyTorch reference `ms_deform_attn_core_pytorch`: per head, bilinear grid_sample of the head's
// channels at K locations per query (align_corners=false, zeros outside), then the weighted sum
// over the K samples. Differentiable w.r.t. value, locations and weights.
#include <torch/torch.h>

namespace flexmap::model {

// value [BS, C, H, W] (M heads of C/M channels, head-major), locations [BS, Q, M, K, 2] normalised
// (x = column in [0,1] across W, y = row in [0,1] across H; pixel-centre convention of grid_sample
// with align_corners=false), weights [BS, Q, M, K] -> [BS, Q, C]. Bilinear, zeros outside the map.
torch::Tensor deformable_attention(const torch::Tensor& value, const torch::Tensor& locations,
                                   const torch::Tensor& weights);

}  // namespace flexmap::model
