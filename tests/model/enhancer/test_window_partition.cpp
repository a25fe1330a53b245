#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/model/enhancer/window_partition.h"
#include "support/catch.h"

using namespace flexmap::model;

TEST_CASE("window partition: split and merge round trip with padding, tiles row-major", "[model][window]") {
  const auto g = window_grid(7, 11, 5);
  CHECK(g.rows == 2);
  CHECK(g.cols == 3);
  CHECK(g.num_windows() == 6);
  CHECK(g.window_tokens() == 25);
  CHECK(g.padded());
  const auto x = torch::arange(2 * 3 * 7 * 11 * 4, torch::kFloat32).view({2, 3, 7, 11, 4});  // [B, S, H, W, C]
  const auto w = window_split(x, g);
  REQUIRE(w.sizes() == torch::IntArrayRef({2, 3, 6, 25, 4}));
  CHECK(torch::equal(window_merge(w, g), x));
  // Token (6, 10): tile (1, 2) = window 5, position (1, 0) inside it = token 5.
  CHECK(torch::equal(w.select(2, 5).select(2, 5), x.select(2, 6).select(2, 10)));
  // Token (3, 7): tile (0, 1) = window 1, position (3, 2) = token 17.
  CHECK(torch::equal(w.select(2, 1).select(2, 17), x.select(2, 3).select(2, 7)));
  // The key mask marks exactly the padded slots: those a split of all-ones leaves at zero.
  const auto mask = window_padding_mask(g);
  REQUIRE(mask.sizes() == torch::IntArrayRef({6, 25}));
  CHECK(mask.scalar_type() == torch::kBool);
  const auto ones = window_split(torch::ones({7, 11, 1}), g).squeeze(-1);  // [M, P]
  CHECK(torch::equal(mask, ones.eq(0)));
  CHECK(mask.sum().item<int64_t>() == 6 * 25 - 7 * 11);
  // Padded slots of the split are zero.
  CHECK(w.masked_select(mask.view({1, 1, 6, 25, 1}).expand_as(w)).abs().sum().item<float>() == 0.0f);
}

TEST_CASE("window partition: window 0 is one window over the map, exact multiples need no padding", "[model][window]") {
  const auto x = torch::randn({3, 6, 9, 2});
  const auto full = window_grid(6, 9, 0);
  CHECK(full.num_windows() == 1);
  CHECK(full.window_tokens() == 54);
  CHECK_FALSE(full.padded());
  CHECK(torch::equal(window_split(x, full), x.reshape({3, 1, 54, 2})));
  CHECK(window_padding_mask(full).any().item<bool>() == false);

  const auto exact = window_grid(6, 9, 3);
  CHECK_FALSE(exact.padded());
  CHECK(exact.num_windows() == 6);
  CHECK(torch::equal(window_merge(window_split(x, exact), exact), x));
  CHECK(window_padding_mask(exact).any().item<bool>() == false);

  const auto big = window_grid(3, 2, 5);  // a window larger than the map: one window, mostly padding
  CHECK(big.num_windows() == 1);
  CHECK(window_padding_mask(big).sum().item<int64_t>() == 25 - 6);
  const auto y = torch::randn({3, 2, 4});
  CHECK(torch::equal(window_merge(window_split(y, big), big), y));
}

TEST_CASE("window partition: bad shapes and windows throw flexmap::Error", "[model][window]") {
  CHECK_THROWS_AS(window_grid(0, 5, 5), flexmap::Error);
  CHECK_THROWS_AS(window_grid(5, 5, -1), flexmap::Error);
  const auto g = window_grid(7, 11, 5);
  CHECK_THROWS_AS(window_split(torch::zeros({7, 10, 3}), g), flexmap::Error);
  CHECK_THROWS_AS(window_split(torch::zeros({7, 11}), g), flexmap::Error);
  CHECK_THROWS_AS(window_merge(torch::zeros({5, 25, 3}), g), flexmap::Error);
}
