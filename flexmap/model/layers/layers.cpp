#include "flexmap/model/layers/layers.h"

namespace flexmap::model {

namespace {
thread_local bool skip_init = false;
}  // namespace

SkipInit::SkipInit(bool on) : previous_(skip_init) { skip_init = skip_init || on; }
SkipInit::~SkipInit() { skip_init = previous_; }
bool SkipInit::active() { return skip_init; }

torch::Tensor linear_tokens(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  auto sizes = x.sizes().vec();
  const auto flat = x.reshape({-1, sizes.back()});
  sizes.back() = weight.size(0);
  const auto y = bias.defined() ? torch::addmm(bias, flat, weight.t()) : torch::mm(flat, weight.t());
  return y.view(sizes);
}

TokenLinearImpl::TokenLinearImpl(int64_t in, int64_t out, bool with_bias) {
  weight = register_parameter("weight", torch::empty({out, in}));
  if (with_bias) bias = register_parameter("bias", torch::empty({out}));
  if (skip_init) return;
  torch::NoGradGuard no_grad;
  weight.normal_(0.0, 0.02).clamp_(-0.04, 0.04);
  if (with_bias) bias.zero_();
}

torch::Tensor TokenLinearImpl::forward(const torch::Tensor& x) { return linear_tokens(x, weight, bias); }

LayerScaleImpl::LayerScaleImpl(int64_t dim, double init_value) {
  gamma = register_parameter("gamma", torch::full({dim}, init_value));
}

torch::Tensor LayerScaleImpl::forward(torch::Tensor x) {
  if (inplace_ok()) return x.mul_(gamma);
  return x * gamma;
}

MlpImpl::MlpImpl(int64_t dim, int64_t hidden) {
  fc1 = register_module("fc1", TokenLinear(dim, hidden));
  fc2 = register_module("fc2", TokenLinear(hidden, dim));
}

torch::Tensor MlpImpl::forward(const torch::Tensor& x) {
  auto h = fc1(x);  // [B, N, hidden]
  h = inplace_ok() ? torch::gelu_(h) : torch::gelu(h);
  return fc2(h);
}

}  // namespace flexmap::model
