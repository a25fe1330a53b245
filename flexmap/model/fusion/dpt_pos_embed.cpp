#include "flexmap/model/fusion/dpt_pos_embed.h"

#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::model {
namespace {

// make_sincos_pos_embed: pos [M] -> [M, width] = [sin(pos om), cos(pos om)], om_i = 100^(-i/(width/2)).
torch::Tensor sincos(const torch::Tensor& pos, int64_t width) {
  const auto omega =
      1.0 / torch::pow(100.0, torch::arange(width / 2, pos.options().dtype(torch::kFloat64)) / (width / 2.0));
  const auto angles = pos.to(torch::kFloat64).reshape({-1, 1}) * omega.view({1, -1});  // [M, width/2]
  return torch::cat({angles.sin(), angles.cos()}, 1);
}

}  // namespace

torch::Tensor dpt_pos_embed(int64_t channels, int64_t h, int64_t w, int64_t image_h, int64_t image_w,
                            const torch::TensorOptions& options) {
  if (channels % 4 != 0)
    throw config_error("", "model.fusion",
                       "DPT position embedding needs channels % 4 == 0, got " + std::to_string(channels));
  if (h < 1 || w < 1 || image_h < 1 || image_w < 1) throw runtime_error("dpt_pos_embed", "empty map or image");
  const double aspect = static_cast<double>(image_w) / static_cast<double>(image_h);
  const double diag = std::sqrt(aspect * aspect + 1.0);
  const double span_x = aspect / diag, span_y = 1.0 / diag;
  const double ex = span_x * static_cast<double>(w - 1) / static_cast<double>(w);
  const double ey = span_y * static_cast<double>(h - 1) / static_cast<double>(h);
  const auto x = torch::linspace(-ex, ex, w, options);          // [w]
  const auto y = torch::linspace(-ey, ey, h, options);          // [h]
  const auto xx = x.view({1, w}).expand({h, w}).reshape({-1});  // meshgrid "xy", row-major
  const auto yy = y.view({h, 1}).expand({h, w}).reshape({-1});
  const auto emb = torch::cat({sincos(xx, channels / 2), sincos(yy, channels / 2)}, 1);  // [h*w, C]
  return emb.to(options.dtype()).t().reshape({channels, h, w});
}

torch::Tensor add_dpt_pos_embed(const torch::Tensor& x, int64_t image_h, int64_t image_w, double ratio) {
  const auto pe = dpt_pos_embed(x.size(1), x.size(2), x.size(3), image_h, image_w, x.options());
  return x + (pe * ratio).unsqueeze(0);
}

}  // namespace flexmap::model
