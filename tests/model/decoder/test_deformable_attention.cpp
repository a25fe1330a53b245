#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/deformable_attention.h"
#include "support/catch.h"

using flexmap::model::deformable_attention;

namespace {

// Naive reference: explicit loops over (bs, q, m, k), hand-written bilinear interpolation at pixel
// coordinates (x*W - 0.5, y*H - 0.5), corners outside the map contribute zero. Built from tensor
// ops on 0-d / [d] slices, so autograd differentiates it w.r.t. value, locations and weights.
torch::Tensor naive_deformable_attention(const torch::Tensor& value, const torch::Tensor& loc,
                                         const torch::Tensor& wts) {
  const int64_t bs = value.size(0), c = value.size(1), h = value.size(2), w = value.size(3);
  const int64_t nq = loc.size(1), m = loc.size(2), k = loc.size(3), d = c / m;
  std::vector<torch::Tensor> rows;
  for (int64_t b = 0; b < bs; ++b) {
    for (int64_t q = 0; q < nq; ++q) {
      std::vector<torch::Tensor> heads;
      for (int64_t mi = 0; mi < m; ++mi) {
        auto acc = torch::zeros({d}, value.options());
        const auto v = value[b].narrow(0, mi * d, d);  // [d, H, W]
        for (int64_t ki = 0; ki < k; ++ki) {
          const auto px = loc[b][q][mi][ki][0] * static_cast<double>(w) - 0.5;
          const auto py = loc[b][q][mi][ki][1] * static_cast<double>(h) - 0.5;
          const auto x0 = static_cast<int64_t>(std::floor(px.item<double>()));
          const auto y0 = static_cast<int64_t>(std::floor(py.item<double>()));
          const auto fx = px - static_cast<double>(x0), fy = py - static_cast<double>(y0);
          auto sample = torch::zeros({d}, value.options());
          for (int64_t dy = 0; dy <= 1; ++dy) {
            for (int64_t dx = 0; dx <= 1; ++dx) {
              const int64_t xi = x0 + dx, yi = y0 + dy;
              if (xi < 0 || xi >= w || yi < 0 || yi >= h) continue;
              const auto cw = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
              sample = sample + cw * v.select(2, xi).select(1, yi);
            }
          }
          acc = acc + wts[b][q][mi][ki] * sample;
        }
        heads.push_back(acc);
      }
      rows.push_back(torch::cat(heads));  // [C]
    }
  }
  return torch::stack(rows).view({bs, nq, c});
}

// Locations whose pixel coordinates lie in [-2, W+2) x [-2, H+2) (many outside the map), with a
// fractional part in [0.1, 0.9]: away from the pixel-grid lines where bilinear has kinks.
torch::Tensor random_locations(int64_t bs, int64_t q, int64_t m, int64_t k, int64_t h, int64_t w) {
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  const auto cell = torch::stack(
      {torch::randint(-2, w + 2, {bs, q, m, k}, opts), torch::randint(-2, h + 2, {bs, q, m, k}, opts)}, -1);
  const auto frac = torch::rand({bs, q, m, k, 2}, opts) * 0.8 + 0.1;
  const auto size = torch::tensor({static_cast<double>(w), static_cast<double>(h)}, opts);
  return (cell + frac + 0.5) / size;
}

}  // namespace

TEST_CASE("deformable_attention matches a naive bilinear reference, in and outside the map", "[model][deformable]") {
  torch::manual_seed(0);
  const int64_t bs = 2, c = 8, m = 2, h = 5, w = 7, q = 6, k = 3;
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  const auto value = torch::randn({bs, c, h, w}, opts);
  const auto loc = random_locations(bs, q, m, k, h, w);
  const auto wts = torch::softmax(torch::randn({bs, q, m, k}, opts), -1);
  const auto out = deformable_attention(value, loc, wts);
  REQUIRE(out.sizes() == torch::IntArrayRef({bs, q, c}));
  const auto ref = naive_deformable_attention(value, loc, wts);
  CHECK((out - ref).abs().max().item<double>() <= 1e-5);
  // Some samples fall fully outside (zero) and some inside: the test covers both regimes.
  const auto pix = loc * torch::tensor({double(w), double(h)}, opts) - 0.5;
  const auto outside =
      (pix.select(-1, 0) < -1) | (pix.select(-1, 0) > w) | (pix.select(-1, 1) < -1) | (pix.select(-1, 1) > h);
  CHECK(outside.any().item<bool>());
  CHECK((~outside).any().item<bool>());
  // float32 inputs give the same result to float precision.
  const auto out32 = deformable_attention(value.to(torch::kFloat32), loc.to(torch::kFloat32), wts.to(torch::kFloat32));
  CHECK((out32.to(torch::kFloat64) - ref).abs().max().item<double>() <= 1e-4);
}

TEST_CASE("deformable_attention gradients w.r.t. value, weights and locations match the naive reference",
          "[model][deformable]") {
  torch::manual_seed(1);
  const int64_t bs = 2, c = 6, m = 3, h = 4, w = 6, q = 5, k = 2;
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  const auto value = torch::randn({bs, c, h, w}, opts).requires_grad_();
  const auto loc = random_locations(bs, q, m, k, h, w).requires_grad_();
  const auto wts = torch::rand({bs, q, m, k}, opts).requires_grad_();
  const auto g = torch::randn({bs, q, c}, opts);

  const auto grads = torch::autograd::grad({(deformable_attention(value, loc, wts) * g).sum()}, {value, loc, wts});
  const auto ref = torch::autograd::grad({(naive_deformable_attention(value, loc, wts) * g).sum()}, {value, loc, wts});
  CHECK((grads[0] - ref[0]).abs().max().item<double>() <= 1e-5);
  CHECK((grads[2] - ref[2]).abs().max().item<double>() <= 1e-5);
  CHECK((grads[1] - ref[1]).abs().max().item<double>() <= 1e-5);
  CHECK(grads[1].abs().max().item<double>() > 0.1);  // the location gradient is not trivially zero
}

TEST_CASE("deformable_attention location gradient passes a finite-difference check", "[model][deformable]") {
  torch::manual_seed(2);
  const int64_t bs = 1, c = 4, m = 2, h = 3, w = 5, q = 4, k = 2;
  const double eps = 1e-6;
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  const auto value = torch::randn({bs, c, h, w}, opts);
  const auto wts = torch::rand({bs, q, m, k}, opts);
  const auto g = torch::randn({bs, q, c}, opts);
  const auto loc = random_locations(bs, q, m, k, h, w).requires_grad_();
  const auto grad = torch::autograd::grad({(deformable_attention(value, loc, wts) * g).sum()}, {loc})[0];

  torch::NoGradGuard no_grad;
  const auto base = loc.detach().reshape({-1});
  auto numeric = torch::zeros_like(base);
  for (int64_t i = 0; i < base.numel(); ++i) {
    auto plus = base.clone(), minus = base.clone();
    plus[i] += eps;
    minus[i] -= eps;
    const double lp = (deformable_attention(value, plus.view(loc.sizes()), wts) * g).sum().item<double>();
    const double lm = (deformable_attention(value, minus.view(loc.sizes()), wts) * g).sum().item<double>();
    numeric[i] = (lp - lm) / (2 * eps);
  }
  CHECK((numeric - grad.reshape({-1})).abs().max().item<double>() <= 1e-5);
  CHECK(numeric.abs().max().item<double>() > 0.1);
}

TEST_CASE("deformable_attention rejects inconsistent shapes", "[model][deformable]") {
  const auto value = torch::zeros({2, 8, 4, 4});
  CHECK_THROWS_AS(deformable_attention(value, torch::zeros({2, 3, 3, 2, 2}), torch::zeros({2, 3, 3, 2})),
                  flexmap::Error);
  CHECK_THROWS_AS(deformable_attention(value, torch::zeros({2, 3, 2, 2, 2}), torch::zeros({2, 3, 2, 3})),
                  flexmap::Error);
  CHECK_THROWS_AS(deformable_attention(value, torch::zeros({1, 3, 2, 2, 2}), torch::zeros({1, 3, 2, 2})),
                  flexmap::Error);
  CHECK_NOTHROW(deformable_attention(value, torch::zeros({2, 3, 2, 2, 2}), torch::zeros({2, 3, 2, 2})));
}
