#include "flexmap/model/layers/rope.h"

#include "flexmap/core/error.h"

namespace flexmap::model {

torch::Tensor frame_positions(int64_t num_special, int64_t grid_h, int64_t grid_w, const torch::Device& device) {
  const auto opts = torch::TensorOptions(torch::kInt64).device(device);
  auto y = torch::arange(grid_h, opts).view({grid_h, 1}).expand({grid_h, grid_w});
  auto x = torch::arange(grid_w, opts).view({1, grid_w}).expand({grid_h, grid_w});
  auto patches = torch::stack({y.reshape({-1}), x.reshape({-1})}, 1) + 1;  // [h*w, 2]
  auto special = torch::zeros({num_special, 2}, opts);
  return torch::cat({special, patches}, 0);
}

RopeTables make_rope_tables(const torch::Tensor& positions, int64_t head_dim, double base, torch::Dtype dtype) {
  if (head_dim % 4 != 0)
    throw runtime_error("rope", "head_dim must be a multiple of 4, got " + std::to_string(head_dim));
  if (positions.dim() != 2 || positions.size(1) != 2) throw runtime_error("rope", "positions must be [N, 2]");
  const int64_t h = head_dim / 2;
  torch::NoGradGuard no_grad;
  // As rope.py: exponents = arange(0, h, 2) / h; inv_freq = 1 / base^exponents (float32).
  const auto exponents =
      torch::arange(0, h, 2, positions.options()).to(torch::kFloat32) / static_cast<double>(h);  // [h/2]
  const auto inv_freq = torch::pow(base, exponents).reciprocal();                                // [h/2]
  auto half = [&](const torch::Tensor& pos, torch::Tensor& c, torch::Tensor& s) {
    auto angles = pos.to(torch::kFloat32).unsqueeze(1) * inv_freq.unsqueeze(0);  // [N, h/2]
    angles = angles.to(dtype);
    const auto cos_q = angles.cos(), sin_q = angles.sin();
    c = torch::cat({cos_q, cos_q}, 1);
    s = torch::cat({-sin_q, sin_q}, 1);  // rotate_half's sign folded in
  };
  torch::Tensor cy, sy, cx, sx;
  half(positions.select(1, 0), cy, sy);
  half(positions.select(1, 1), cx, sx);
  return {torch::cat({cy, cx}, 1).contiguous(), torch::cat({sy, sx}, 1).contiguous()};
}

RopeTables repeat_rope_tables(const RopeTables& tables, int64_t times) {
  if (times == 1) return tables;
  return {tables.cos.repeat({times, 1}), tables.sin.repeat({times, 1})};
}

torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& tables, int64_t token_dim) {
  const int64_t d = x.size(-1);
  const int64_t n = x.size(token_dim);
  if (tables.cos.size(0) != n || tables.cos.size(1) != d) {
    throw runtime_error("rope", "tables [" + std::to_string(tables.cos.size(0)) + ", " +
                                    std::to_string(tables.cos.size(1)) + "] do not fit " + std::to_string(n) +
                                    " tokens of width " + std::to_string(d));
  }
  // Table shape broadcast against x: [N, d] followed by singleton dims between token and channel.
  std::vector<int64_t> shape = {n};
  for (int64_t k = token_dim + 1; k < -1; ++k) shape.push_back(1);
  shape.push_back(d);
  const auto cos = tables.cos.view(shape), sin = tables.sin.view(shape);
  // swap_quarters: [a, b | c, e] -> [b, a | e, c] within each half (width d/2, quarters d/4).
  auto sizes = x.sizes().vec();
  sizes.back() = 2;
  sizes.push_back(2);
  sizes.push_back(d / 4);
  const auto swapped = x.reshape(sizes).flip({-2}).reshape(x.sizes());
  return x * cos + swapped * sin;
}

}  // namespace flexmap::model
