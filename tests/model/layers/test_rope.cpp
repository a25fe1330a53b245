#include <cmath>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/model/layers/rope.h"
#include "support/catch.h"

using namespace flexmap::model;

TEST_CASE("frame_positions: special tokens at (0,0), patches row-major shifted by one", "[model][rope]") {
  const auto pos = frame_positions(2, 2, 3);
  const auto expected = torch::tensor({0, 0, 0, 0, 1, 1, 1, 2, 1, 3, 2, 1, 2, 2, 2, 3}, torch::kInt64).view({8, 2});
  CHECK(torch::equal(pos, expected));
}

TEST_CASE("2D RoPE matches a hand-computed rotation", "[model][rope]") {
  // head_dim 8: half width h = 4, inv_freq = [1, 100^-0.5 = 0.1]; a token at (y=2, x=3) and a special token.
  const auto pos = torch::tensor({2, 3, 0, 0}, torch::kInt64).view({2, 2});
  const auto tables = make_rope_tables(pos, 8, 100.0, torch::kFloat32);
  const auto t =
      torch::arange(8, torch::kFloat32).view({1, 1, 1, 8}).expand({1, 1, 2, 8}).contiguous();  // [B, H, N, d]
  const auto out = apply_rope(t, tables, -2);
  const double c2 = std::cos(2.0), s2 = std::sin(2.0), c02 = std::cos(0.2), s02 = std::sin(0.2);
  const double c3 = std::cos(3.0), s3 = std::sin(3.0), c03 = std::cos(0.3), s03 = std::sin(0.3);
  // y half [0,1,2,3]: a = [0,1], b = [2,3] -> [a*cos - b*sin, b*cos + a*sin]
  // x half [4,5,6,7]: a = [4,5], b = [6,7]
  const std::vector<double> expected = {0 * c2 - 2 * s2, 1 * c02 - 3 * s02, 2 * c2 + 0 * s2, 3 * c02 + 1 * s02,
                                        4 * c3 - 6 * s3, 5 * c03 - 7 * s03, 6 * c3 + 4 * s3, 7 * c03 + 5 * s03};
  for (int i = 0; i < 8; ++i) CHECK(out[0][0][0][i].item<double>() == Approx(expected[i]).margin(1e-6));
  // Position (0, 0) is the identity.
  CHECK(torch::allclose(out[0][0][1], t[0][0][1]));
}

TEST_CASE("RoPE on [B, N, H, d] equals RoPE on [B, H, N, d]", "[model][rope]") {
  torch::manual_seed(0);
  const auto pos = frame_positions(3, 4, 5);  // 23 tokens
  const auto tables = make_rope_tables(pos, 16, 100.0, torch::kFloat32);
  const auto x = torch::randn({2, 3, 23, 16});  // [B, H, N, d]
  const auto a = apply_rope(x, tables, -2);
  const auto b = apply_rope(x.transpose(1, 2).contiguous(), tables, -3).transpose(1, 2);
  CHECK(torch::allclose(a, b, 0, 0));
  // A rotation keeps each (pair-wise) norm: the whole vector norm is unchanged.
  CHECK(torch::allclose(a.norm(2, -1), x.norm(2, -1), 1e-5, 1e-5));
}

TEST_CASE("repeat_rope_tables tiles the frame tables for global attention", "[model][rope]") {
  const auto tables = make_rope_tables(frame_positions(1, 2, 2), 8, 100.0, torch::kFloat32);
  const auto rep = repeat_rope_tables(tables, 3);
  REQUIRE(rep.cos.size(0) == 15);
  CHECK(torch::equal(rep.cos.narrow(0, 10, 5), tables.cos));
  CHECK(torch::equal(rep.sin.narrow(0, 5, 5), tables.sin));
}

TEST_CASE("RoPE rejects tables that do not fit", "[model][rope]") {
  const auto tables = make_rope_tables(frame_positions(1, 2, 2), 8, 100.0, torch::kFloat32);
  CHECK_THROWS_AS(apply_rope(torch::zeros({1, 1, 4, 8}), tables, -2), flexmap::Error);
  CHECK_THROWS_AS(make_rope_tables(frame_positions(1, 2, 2), 6, 100.0, torch::kFloat32), flexmap::Error);
}
