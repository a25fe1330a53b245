#include "flexmap/model/enhancer/window_partition.h"

#include <string>
#include <vector>

#include <ATen/ATen.h>

#include "flexmap/core/error.h"

namespace flexmap::model {

namespace {

std::string shape(const torch::Tensor& t) { return c10::str(t.sizes()); }

}  // namespace

WindowGrid window_grid(int64_t height, int64_t width, int64_t window) {
  if (height < 1 || width < 1 || window < 0) {
    throw runtime_error("window_grid", "needs H, W >= 1 and window >= 0, got H=" + std::to_string(height) +
                                           " W=" + std::to_string(width) + " window=" + std::to_string(window));
  }
  WindowGrid g;
  g.height = height;
  g.width = width;
  g.tile_h = window == 0 ? height : window;
  g.tile_w = window == 0 ? width : window;
  g.rows = (height + g.tile_h - 1) / g.tile_h;
  g.cols = (width + g.tile_w - 1) / g.tile_w;
  return g;
}

torch::Tensor window_split(const torch::Tensor& x, const WindowGrid& g) {
  if (x.dim() < 3 || x.size(-3) != g.height || x.size(-2) != g.width) {
    throw runtime_error("window_split", "expected [..., " + std::to_string(g.height) + ", " + std::to_string(g.width) +
                                            ", C], got " + shape(x));
  }
  std::vector<int64_t> lead(x.sizes().begin(), x.sizes().end() - 3);
  const int64_t c = x.size(-1);
  const int64_t pad_h = g.rows * g.tile_h - g.height, pad_w = g.cols * g.tile_w - g.width;
  auto flat = x.reshape({-1, g.height, g.width, c});                                              // [N, H, W, C]
  if (pad_h > 0 || pad_w > 0) flat = at::constant_pad_nd(flat, {0, 0, 0, pad_w, 0, pad_h}, 0.0);  // [N, Hp, Wp, C]
  const auto tiles = flat.view({flat.size(0), g.rows, g.tile_h, g.cols, g.tile_w, c})
                         .permute({0, 1, 3, 2, 4, 5});  // [N, rows, cols, th, tw, C]
  auto out_sizes = lead;
  out_sizes.insert(out_sizes.end(), {g.num_windows(), g.window_tokens(), c});
  return tiles.contiguous().view(out_sizes);  // [..., M, P, C]
}

torch::Tensor window_merge(const torch::Tensor& windows, const WindowGrid& g) {
  if (windows.dim() < 3 || windows.size(-3) != g.num_windows() || windows.size(-2) != g.window_tokens()) {
    throw runtime_error("window_merge", "expected [..., " + std::to_string(g.num_windows()) + ", " +
                                            std::to_string(g.window_tokens()) + ", C], got " + shape(windows));
  }
  std::vector<int64_t> lead(windows.sizes().begin(), windows.sizes().end() - 3);
  const int64_t c = windows.size(-1);
  const auto tiles = windows.reshape({-1, g.rows, g.cols, g.tile_h, g.tile_w, c})
                         .permute({0, 1, 3, 2, 4, 5})                              // [N, rows, th, cols, tw, C]
                         .reshape({-1, g.rows * g.tile_h, g.cols * g.tile_w, c});  // [N, Hp, Wp, C]
  auto out_sizes = lead;
  out_sizes.insert(out_sizes.end(), {g.height, g.width, c});
  return tiles.narrow(1, 0, g.height).narrow(2, 0, g.width).contiguous().view(out_sizes);  // [..., H, W, C]
}

torch::Tensor window_padding_mask(const WindowGrid& g) {
  const auto opts = torch::TensorOptions().dtype(torch::kLong);
  // Map coordinates of every (window, token) slot.
  const auto win = torch::arange(g.num_windows(), opts).unsqueeze(1);    // [M, 1]
  const auto tok = torch::arange(g.window_tokens(), opts).unsqueeze(0);  // [1, P]
  const auto row = win.div(g.cols, "floor") * g.tile_h + tok.div(g.tile_w, "floor");
  const auto col = win.remainder(g.cols) * g.tile_w + tok.remainder(g.tile_w);
  return row.ge(g.height).logical_or(col.ge(g.width));  // [M, P]
}

}  // namespace flexmap::model
