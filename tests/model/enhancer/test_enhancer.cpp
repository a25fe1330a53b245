#include <torch/torch.h>

#include <utility>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/model/enhancer/enhancer.h"
#include "support/catch.h"

using namespace flexmap::model;

namespace {

constexpr int64_t kDim = 16;

EnhancerOptions small_options(int64_t layers, int64_t window) {
  return EnhancerOptions().num_layers(layers).num_heads(4).window(window).ffn_dims(32).max_time_offset(4);
}

// Frame ids of a V x T grid in time-major order: s = t*V + v.
std::pair<torch::Tensor, torch::Tensor> grid_ids(int64_t v, int64_t t) {
  const auto s = torch::arange(v * t, torch::kLong);
  return {s.remainder(v), s.div(v, "floor")};
}

void copy_parameters(torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  const auto src = from.named_parameters();
  for (auto& p : to.named_parameters()) p.value().copy_(src[p.key()]);
}

// Largest absolute change per frame: [B, S, C, H, W] -> [S].
torch::Tensor frame_change(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().amax(std::vector<int64_t>{0, 2, 3, 4});
}

}  // namespace

TEST_CASE("enhancer: shapes for several V x T grids, one module, H and W not multiples of the window",
          "[model][enhancer]") {
  torch::manual_seed(0);
  SpatialTemporalEnhancer enh(small_options(2, 5), kDim);
  for (const auto& [v, t] : std::vector<std::pair<int64_t, int64_t>>{{1, 1}, {1, 4}, {2, 3}, {6, 2}}) {
    INFO("V=" << v << " T=" << t);
    const auto [nu, tau] = grid_ids(v, t);
    const auto x = torch::randn({2, v * t, kDim, 6, 9});
    const auto y = enh(x, nu, tau);
    REQUIRE(y.sizes() == x.sizes());
    CHECK(y.is_contiguous());
    CHECK(torch::isfinite(y).all().item<bool>());
    CHECK((y - x).abs().max().item<float>() > 1e-3f);  // it does something
  }
}

TEST_CASE("enhancer: parameter keys and the disabled switch", "[model][enhancer]") {
  SpatialTemporalEnhancer enh(small_options(2, 5), kDim);
  const auto p = enh->named_parameters();
  for (const auto* key :
       {"time_embed", "layers.0.cross_norm.weight", "layers.0.cross_attn.in_proj_weight",
        "layers.0.cross_attn.in_proj_bias", "layers.0.cross_attn.out_proj.weight", "layers.0.cross_attn.out_proj.bias",
        "layers.1.temporal_norm.bias", "layers.1.temporal_attn.in_proj_weight", "layers.1.ffn_norm.weight",
        "layers.1.ffn_fc1.weight", "layers.1.ffn_fc2.bias"}) {
    CHECK(p.contains(key));
  }
  CHECK(p["time_embed"].sizes() == torch::IntArrayRef({4, kDim}));
  CHECK(p["layers.0.cross_attn.in_proj_weight"].sizes() == torch::IntArrayRef({3 * kDim, kDim}));
  CHECK(p["layers.0.ffn_fc1.weight"].sizes() == torch::IntArrayRef({32, kDim}));
  CHECK(p.size() == 1 + 2 * (3 * 2 + 2 * 4 + 4));

  SpatialTemporalEnhancer off(small_options(2, 5).enabled(false), kDim);
  CHECK(off->parameters().empty());
  const auto [nu, tau] = grid_ids(2, 2);
  const auto x = torch::randn({1, 4, kDim, 3, 4});
  CHECK(torch::equal(off(x, nu, tau), x));
  CHECK_THROWS_AS(off(x, nu.narrow(0, 0, 3), tau.narrow(0, 0, 3)), flexmap::Error);  // still checked
  CHECK_THROWS_AS(SpatialTemporalEnhancer(small_options(1, 5).num_heads(3), kDim), flexmap::Error);
}

TEST_CASE("enhancer: cross-view attention mixes only frames of the same tau, temporal only of the same nu",
          "[model][enhancer]") {
  torch::manual_seed(1);
  const int64_t nv = 3, nt = 3;
  // Frames in a scrambled order: grouping must follow the ids, not the positions.
  const auto perm = torch::tensor(std::vector<int64_t>{4, 7, 0, 8, 2, 5, 1, 6, 3});
  const auto [nu0, tau0] = grid_ids(nv, nt);
  const auto nu = nu0.index_select(0, perm), tau = tau0.index_select(0, perm);
  const auto x = torch::randn({2, nv * nt, kDim, 4, 6});
  const int64_t f = 3;  // the perturbed frame
  const int64_t f_nu = nu[f].item<int64_t>(), f_tau = tau[f].item<int64_t>();
  auto xp = x.clone();
  xp.select(1, f).add_(torch::randn({2, kDim, 4, 6}));

  for (const bool cross_only : {true, false}) {
    INFO((cross_only ? "cross-view path only" : "temporal path only"));
    SpatialTemporalEnhancer enh(small_options(1, 5), kDim);
    {
      torch::NoGradGuard no_grad;
      auto& layer = *enh->layers[0]->as<EnhancerLayer>();
      auto& off = cross_only ? *layer.temporal_attn : *layer.cross_attn;  // silence the other path
      off.out_proj->weight.zero_();
      off.out_proj->bias.zero_();
    }
    const auto change = frame_change(enh(xp, nu, tau), enh(x, nu, tau));  // [S]
    for (int64_t s = 0; s < nv * nt; ++s) {
      const bool shares = cross_only ? tau[s].item<int64_t>() == f_tau : nu[s].item<int64_t>() == f_nu;
      INFO("frame " << s << " change " << change[s].item<float>());
      if (shares) {
        CHECK(change[s].item<float>() > 1e-3f);
      } else {
        CHECK(change[s].item<float>() <= 1e-6f);
      }
    }
  }
  // Both paths: two hops reach every frame within one layer.
  SpatialTemporalEnhancer full(small_options(1, 5), kDim);
  CHECK(frame_change(full(xp, nu, tau), full(x, nu, tau)).min().item<float>() > 1e-4f);
}

TEST_CASE("enhancer: windowed attention is local to a tile, window 0 is global", "[model][enhancer]") {
  torch::manual_seed(2);
  const auto [nu, tau] = grid_ids(2, 2);
  const int64_t h = 7, w = 8, r0 = 6, c0 = 4;  // token (6, 4) lies in tile (1, 1) of window 3: rows 6, cols 3-5
  const auto x = torch::randn({1, 4, kDim, h, w});
  auto xp = x.clone();
  xp.select(1, 0).select(2, r0).select(2, c0).add_(torch::randn({1, kDim}));  // frame 0 (nu 0, tau 0) only
  SpatialTemporalEnhancer local(small_options(1, 3), kDim);
  const auto diff = (local(xp, nu, tau) - local(x, nu, tau)).abs().amax(2);  // [1, S, H, W]
  auto in_tile = torch::zeros({h, w}, torch::kBool);
  in_tile.narrow(0, 6, 1).narrow(1, 3, 3).fill_(true);
  const auto in_tile_all = in_tile.view({1, 1, h, w}).expand_as(diff);
  CHECK(diff.masked_select(in_tile_all.logical_not()).max().item<float>() <= 1e-6f);
  CHECK(diff.masked_select(in_tile_all).min().item<float>() > 1e-5f);  // every frame: two hops

  SpatialTemporalEnhancer global(small_options(1, 0), kDim);
  copy_parameters(*local, *global);
  const auto diff0 = (global(xp, nu, tau) - global(x, nu, tau)).abs().amax(2);
  CHECK(diff0.min().item<float>() > 1e-6f);
}

TEST_CASE("enhancer: padded keys are masked, each tile equals full attention on its crop", "[model][enhancer]") {
  torch::manual_seed(3);
  const auto [nu, tau] = grid_ids(2, 3);
  const int64_t h = 7, w = 8, win = 5;  // tiles 5x5, 5x3, 2x5, 2x3
  const auto x = torch::randn({2, 6, kDim, h, w});
  SpatialTemporalEnhancer windowed(small_options(2, win), kDim);
  SpatialTemporalEnhancer full(small_options(2, 0), kDim);
  copy_parameters(*windowed, *full);
  const auto y = windowed(x, nu, tau);
  for (int64_t r = 0; r < h; r += win) {
    for (int64_t c = 0; c < w; c += win) {
      const int64_t th = std::min(win, h - r), tw = std::min(win, w - c);
      INFO("tile at " << r << ", " << c);
      const auto crop = x.narrow(3, r, th).narrow(4, c, tw).contiguous();
      const auto ref = full(crop, nu, tau);
      const auto got = y.narrow(3, r, th).narrow(4, c, tw);
      CHECK((got - ref).abs().max().item<float>() <= 1e-5f);
    }
  }
}

TEST_CASE("enhancer: permuting the frames permutes the output, ids are used only relatively", "[model][enhancer]") {
  torch::manual_seed(4);
  SpatialTemporalEnhancer enh(small_options(2, 5), kDim);
  const auto [nu, tau] = grid_ids(2, 3);
  const auto x = torch::randn({2, 6, kDim, 6, 9});
  const auto y = enh(x, nu, tau);
  const auto perm = torch::tensor(std::vector<int64_t>{5, 2, 0, 4, 1, 3});
  const auto yp = enh(x.index_select(1, perm), nu.index_select(0, perm), tau.index_select(0, perm));
  CHECK((yp - y.index_select(1, perm)).abs().max().item<float>() <= 1e-5f);
  // Shifted times and relabelled streams (order kept) give the same result.
  const auto y_shift = enh(x, nu * 7 + 3, tau + 100);
  CHECK((y_shift - y).abs().max().item<float>() <= 1e-6f);
  // int32 ids are accepted.
  CHECK((enh(x, nu.to(torch::kInt), tau.to(torch::kInt)) - y).abs().max().item<float>() <= 1e-6f);
}

TEST_CASE("enhancer: time-offset row is max tau - tau, clamped to max_time_offset - 1", "[model][enhancer]") {
  torch::manual_seed(5);
  const auto [nu, tau] = grid_ids(2, 3);  // offsets 2, 1, 0
  const auto x = torch::randn({1, 6, kDim, 4, 5});
  SpatialTemporalEnhancer clamped(small_options(1, 5).max_time_offset(2), kDim);  // rows 1, 1, 0
  SpatialTemporalEnhancer wide(small_options(1, 5).max_time_offset(8), kDim);
  {
    torch::NoGradGuard no_grad;
    clamped->time_embed.normal_(0.0, 1.0);  // large enough to matter
    const auto src = clamped->named_parameters();
    for (auto& p : wide->named_parameters()) {
      if (p.key() != "time_embed") p.value().copy_(src[p.key()]);
    }
    wide->time_embed.normal_(0.0, 1.0);
    wide->time_embed.narrow(0, 0, 2).copy_(clamped->time_embed);
    wide->time_embed[2].copy_(clamped->time_embed[1]);  // what the clamp does for offset 2
  }
  const auto y = clamped(x, nu, tau);
  CHECK((wide(x, nu, tau) - y).abs().max().item<float>() <= 1e-6f);
  {
    torch::NoGradGuard no_grad;
    wide->time_embed[2].add_(1.0);  // row 2 is used by tau = 0
  }
  CHECK((wide(x, nu, tau) - y).abs().max().item<float>() > 1e-4f);
  {
    torch::NoGradGuard no_grad;
    wide->time_embed[2].copy_(clamped->time_embed[1]);
    wide->time_embed[5].add_(1.0);  // offset 5 does not occur
  }
  CHECK((wide(x, nu, tau) - y).abs().max().item<float>() <= 1e-6f);
  // Offsets count back from the latest time: taus {0, 1, 5} use rows {5, 4, 0}, not 1 or 2.
  const auto tau_gap = torch::tensor(std::vector<int64_t>{0, 0, 1, 1, 5, 5});
  const auto y_gap = wide(x, nu, tau_gap);
  for (const int64_t row : {1, 2, 4}) {
    const auto saved = wide->time_embed[row].detach().clone();
    {
      torch::NoGradGuard no_grad;
      wide->time_embed[row].add_(1.0);
    }
    const float change = (wide(x, nu, tau_gap) - y_gap).abs().max().item<float>();
    INFO("row " << row << " change " << change);
    if (row == 4) {
      CHECK(change > 1e-4f);
    } else {
      CHECK(change <= 1e-6f);
    }
    torch::NoGradGuard no_grad;
    wide->time_embed[row].copy_(saved);
  }
}

TEST_CASE("enhancer: invalid (nu, tau) grids and shapes throw flexmap::Error", "[model][enhancer]") {
  SpatialTemporalEnhancer enh(small_options(1, 5), kDim);
  const auto x = torch::randn({1, 4, kDim, 3, 3});
  const auto ids = [](std::vector<int64_t> v) { return torch::tensor(v, torch::kLong); };
  CHECK_THROWS_WITH(enh(x, ids({0, 0, 1, 1}), ids({0, 0, 1, 1})), Catch::Contains("same (stream, time)"));
  CHECK_NOTHROW(enh(x, ids({0, 1, 0, 1}), ids({0, 0, 1, 1})));
  CHECK_THROWS_WITH(enh(x.narrow(1, 0, 3), ids({0, 1, 0}), ids({0, 0, 1})), Catch::Contains("full grid"));
  CHECK_THROWS_WITH(enh(x, ids({0, 1, 2, 3}), ids({0, 0, 0, 1})), Catch::Contains("full grid"));
  CHECK_THROWS_AS(enh(x, ids({0, 1, 0}), ids({0, 0, 1})), flexmap::Error);                          // S mismatch
  CHECK_THROWS_AS(enh(x, ids({0, 1, 0, 1}).view({2, 2}), ids({0, 0, 1, 1})), flexmap::Error);       // not 1-D
  CHECK_THROWS_AS(enh(x, torch::tensor({0.f, 1.f, 0.f, 1.f}), ids({0, 0, 1, 1})), flexmap::Error);  // not integer
  CHECK_THROWS_AS(enh(torch::randn({1, 4, kDim + 1, 3, 3}), ids({0, 1, 0, 1}), ids({0, 0, 1, 1})), flexmap::Error);
  CHECK_THROWS_AS(enh(torch::randn({4, kDim, 3, 3}), ids({0, 1, 0, 1}), ids({0, 0, 1, 1})), flexmap::Error);
}

TEST_CASE("enhancer: finite gradients for every parameter, graph and no-graph paths agree", "[model][enhancer]") {
  torch::manual_seed(6);
  SpatialTemporalEnhancer enh(small_options(2, 3).dropout(0.1), kDim);
  const auto [nu, tau] = grid_ids(2, 2);
  const auto x = torch::randn({2, 4, kDim, 5, 7}).requires_grad_(true);
  enh->train();
  const auto loss = enh(x, nu, tau).square().mean();
  loss.backward();
  for (const auto& p : enh->named_parameters()) {
    INFO(p.key());
    REQUIRE(p.value().grad().defined());
    CHECK(torch::isfinite(p.value().grad()).all().item<bool>());
    CHECK(p.value().grad().abs().sum().item<float>() > 0.0f);
  }
  CHECK(torch::isfinite(x.grad()).all().item<bool>());

  enh->eval();
  const auto y_graph = enh(x, nu, tau);
  torch::NoGradGuard no_grad;
  const int threads = at::get_num_threads();
  for (const int nt : {1, 2}) {  // serial units, and units in parallel with single-threaded BLAS
    at::set_num_threads(nt);
    INFO("threads " << nt);
    CHECK((enh(x, nu, tau) - y_graph).abs().max().item<float>() <= 1e-5f);
  }
  // Query chunks of 4 rows (the last one partial): G = 2 * 2 * 6 groups x 4 heads x N = 18 keys, fp32.
  for (auto& layer : *enh->layers) {
    for (auto* attn : {layer->as<EnhancerLayer>()->cross_attn.get(), layer->as<EnhancerLayer>()->temporal_attn.get()}) {
      attn->score_budget_bytes = 4 * (24 * 4 * 18 * 4);
    }
  }
  for (const int nt : {1, 2}) {
    at::set_num_threads(nt);
    INFO("threads " << nt << ", chunked");
    CHECK((enh(x, nu, tau) - y_graph).abs().max().item<float>() <= 1e-5f);
  }
  at::set_num_threads(threads);
}
