#include "flexmap/model/decoder/deformable_attention.h"

#include "flexmap/core/error.h"

namespace flexmap::model {

torch::Tensor deformable_attention(const torch::Tensor& value, const torch::Tensor& locations,
                                   const torch::Tensor& weights) {
  if (value.dim() != 4 || locations.dim() != 5 || locations.size(4) != 2 || weights.dim() != 4) {
    throw input_error("deformable_attention",
                      "expected value [BS, C, H, W], locations [BS, Q, M, K, 2], weights "
                      "[BS, Q, M, K], got " +
                          c10::str(value.sizes()) + ", " + c10::str(locations.sizes()) + ", " +
                          c10::str(weights.sizes()));
  }
  const int64_t bs = value.size(0), c = value.size(1), h = value.size(2), w = value.size(3);
  const int64_t q = locations.size(1), m = locations.size(2), k = locations.size(3);
  if (locations.size(0) != bs || weights.sizes() != locations.sizes().slice(0, 4) || m < 1 || c % m != 0) {
    throw input_error("deformable_attention", "inconsistent shapes: value " + c10::str(value.sizes()) + ", locations " +
                                                  c10::str(locations.sizes()) + ", weights " +
                                                  c10::str(weights.sizes()) +
                                                  " (need matching BS, Q, M, K and C divisible by M)");
  }
  const int64_t d = c / m;
  const auto v = value.reshape({bs * m, d, h, w});                                            // [BS*M, d, H, W]
  const auto grid = (locations.permute({0, 2, 1, 3, 4}).reshape({bs * m, q, k, 2})) * 2 - 1;  // [BS*M, Q, K, 2]
  const auto sampled = torch::grid_sampler(v, grid, /*interpolation bilinear*/ 0, /*padding zeros*/ 0,
                                           /*align_corners=*/false);        // [BS*M, d, Q, K]
  const auto a = weights.permute({0, 2, 1, 3}).reshape({bs * m, 1, q, k});  // [BS*M, 1, Q, K]
  const auto out = (sampled * a).sum(-1);                                   // [BS*M, d, Q]
  return out.view({bs, c, q}).transpose(1, 2);                              // [BS, Q, C]
}

}  // namespace flexmap::model
