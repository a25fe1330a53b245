#include "flexmap/model/vggt/patch_embed.h"

#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/model/layers/activation_checkpoint.h"

namespace flexmap::model::vggt {

ConvPatchifyImpl::ConvPatchifyImpl(int64_t patch_size, int64_t embed_dim) {
  proj =
      register_module("proj", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, embed_dim, patch_size).stride(patch_size)));
}

torch::Tensor ConvPatchifyImpl::forward(const torch::Tensor& images) {
  return proj(images).flatten(2).transpose(1, 2).contiguous();  // [N, P, C]
}

DinoPatchEmbedImpl::DinoPatchEmbedImpl(const AggregatorOptions& o)
    : patch_size(o.patch_size()),
      num_register_tokens(o.num_register_tokens()),
      activation_checkpointing(o.activation_checkpointing()) {
  const int64_t c = o.embed_dim();
  const int64_t grid = o.img_size() / o.patch_size();
  cls_token = register_parameter("cls_token", torch::randn({1, 1, c}) * 1e-6);
  pos_embed = register_parameter("pos_embed", (torch::randn({1, 1 + grid * grid, c}) * 0.02).clamp_(-0.04, 0.04));
  if (num_register_tokens > 0) {
    register_tokens = register_parameter("register_tokens", torch::randn({1, num_register_tokens, c}) * 1e-6);
  }
  mask_token = register_parameter("mask_token", torch::zeros({1, c}));
  patch_embed = register_module("patch_embed", ConvPatchify(o.patch_size(), c));
  blocks = register_module("blocks", torch::nn::ModuleList());
  const auto& pe = o.patch_embed();
  for (int64_t i = 0; i < pe.depth(); ++i) {
    blocks->push_back(Block(BlockOptions(c, pe.num_heads()).mlp_ratio(pe.mlp_ratio()).norm_eps(1e-6).init_values(1.0)));
  }
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c}).eps(1e-6)));
}

torch::Tensor DinoPatchEmbedImpl::interpolate_pos_encoding(int64_t grid_h, int64_t grid_w, bool square_image) const {
  const int64_t n = pos_embed.size(1) - 1;
  const int64_t c = pos_embed.size(2);
  // As the official code: the stored table is used as is only for a square image of that grid.
  if (grid_h * grid_w == n && square_image) return pos_embed;
  const auto m = static_cast<int64_t>(std::lround(std::sqrt(static_cast<double>(n))));
  if (m * m != n) throw runtime_error("patch_embed.pos_embed", "the stored grid is not square");
  const auto table = pos_embed.to(torch::kFloat32);
  const auto cls = table.narrow(1, 0, 1);                                          // [1, 1, C]
  auto patch = table.narrow(1, 1, n).reshape({1, m, m, c}).permute({0, 3, 1, 2});  // [1, C, M, M]
  patch = torch::nn::functional::interpolate(patch, torch::nn::functional::InterpolateFuncOptions()
                                                        .size(std::vector<int64_t>{grid_h, grid_w})
                                                        .mode(torch::kBicubic)
                                                        .align_corners(false)
                                                        .antialias(true));
  patch = patch.permute({0, 2, 3, 1}).reshape({1, grid_h * grid_w, c});
  return torch::cat({cls, patch}, 1).to(pos_embed.scalar_type());
}

torch::Tensor DinoPatchEmbedImpl::forward(const torch::Tensor& images) {
  const int64_t n = images.size(0), h = images.size(2), w = images.size(3);
  if (h % patch_size != 0 || w % patch_size != 0) {
    throw input_error("patch_embed", "image size " + std::to_string(h) + "x" + std::to_string(w) +
                                         " is not a multiple of the patch size " + std::to_string(patch_size));
  }
  auto x = patch_embed(images);                           // [N, P, C]
  x = torch::cat({cls_token.expand({n, -1, -1}), x}, 1);  // [N, 1+P, C]
  x = x + interpolate_pos_encoding(h / patch_size, w / patch_size, h == w);
  if (num_register_tokens > 0) {
    x = torch::cat({x.narrow(1, 0, 1), register_tokens.expand({n, -1, -1}), x.narrow(1, 1, x.size(1) - 1)}, 1);
  }
  for (const auto& blk : *blocks) {
    const auto block = std::dynamic_pointer_cast<BlockImpl>(blk);
    if (activation_checkpointing && torch::GradMode::is_enabled()) {
      x = checkpoint([block](const torch::Tensor& in) { return block->forward(in); }, x, block->parameters());
    } else {
      x = block->forward(x);
    }
  }
  x = norm(x);
  const int64_t start = 1 + num_register_tokens;
  return x.narrow(1, start, x.size(1) - start);  // [N, P, C]
}

}  // namespace flexmap::model::vggt
