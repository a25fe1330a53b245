#include "flexmap/model/fusion/dpt_blocks.h"

namespace flexmap::model {
namespace F = torch::nn::functional;

ResidualConvUnitImpl::ResidualConvUnitImpl(int64_t features) {
  const auto conv = torch::nn::Conv2dOptions(features, features, 3).padding(1).bias(true);
  conv1 = register_module("conv1", torch::nn::Conv2d(conv));
  conv2 = register_module("conv2", torch::nn::Conv2d(conv));
}

torch::Tensor ResidualConvUnitImpl::forward(const torch::Tensor& x) {
  const auto r = torch::relu(x);
  return r + conv2(torch::relu(conv1(r)));
}

FeatureFusionBlockImpl::FeatureFusionBlockImpl(int64_t features, bool residual) : has_residual(residual) {
  if (has_residual) resConfUnit1 = register_module("resConfUnit1", ResidualConvUnit(features));
  resConfUnit2 = register_module("resConfUnit2", ResidualConvUnit(features));
  out_conv = register_module("out_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(features, features, 1).bias(true)));
}

torch::Tensor FeatureFusionBlockImpl::forward(const torch::Tensor& x0, const torch::Tensor& x1,
                                              std::vector<int64_t> size, bool resize_first) {
  auto out = has_residual ? x0 + resConfUnit1(x1) : x0;
  if (size.empty()) size = {out.size(2) * 2, out.size(3) * 2};
  if (resize_first) return out_conv(resConfUnit2(resize_bilinear(out, std::move(size))));
  return out_conv(resize_bilinear(resConfUnit2(out), std::move(size)));
}

torch::Tensor resize_bilinear(const torch::Tensor& x, std::vector<int64_t> size) {
  if (x.size(2) == size[0] && x.size(3) == size[1]) return x;  // align_corners=true at equal size is the identity
  return F::interpolate(x, F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(true));
}

}  // namespace flexmap::model
