#pragma once
// Window partition of a token map for windowed attention (spatial-temporal enhancer, docs/design.md 1.3):
// an H x W map is zero-padded at the bottom / right up to multiples of the window side and cut into
// rows x cols tiles of window x window tokens, tiles row-major, tokens row-major inside a tile.
// window = 0 means one tile covering the whole map (no padding). The padded tokens are marked by
// the key mask so attention can ignore them; merging drops them again.
#include <cstdint>

#include <torch/types.h>

namespace flexmap::model {

struct WindowGrid {
  int64_t height = 0, width = 0;   // H, W of the map
  int64_t tile_h = 0, tile_w = 0;  // tile side (window, or H / W for window = 0)
  int64_t rows = 0, cols = 0;      // tiles per column / row: ceil(H / tile_h), ceil(W / tile_w)

  int64_t num_windows() const { return rows * cols; }        // M
  int64_t window_tokens() const { return tile_h * tile_w; }  // P
  bool padded() const { return rows * tile_h != height || cols * tile_w != width; }
};

// The tiling of an H x W map (H, W >= 1) with square windows of side `window` (>= 0).
WindowGrid window_grid(int64_t height, int64_t width, int64_t window);

// x [..., H, W, C] -> [..., M, P, C] (a new contiguous tensor; padded tokens are zero).
torch::Tensor window_split(const torch::Tensor& x, const WindowGrid& grid);

// windows [..., M, P, C] -> [..., H, W, C] (padded tokens dropped). Inverse of window_split.
torch::Tensor window_merge(const torch::Tensor& windows, const WindowGrid& grid);

// [M, P] bool, true where the token is padding (outside the H x W map).
torch::Tensor window_padding_mask(const WindowGrid& grid);

}  // namespace flexmap::model
