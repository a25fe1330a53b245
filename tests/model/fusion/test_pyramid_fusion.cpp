#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/fusion/dpt_pos_embed.h"
#include "flexmap/model/fusion/pyramid_fusion.h"
#include "flexmap/model/vggt/aggregator.h"
#include "support/catch.h"
#include "support/vggt_fixture.h"

using namespace flexmap::model;
using flexmap::testing::find_tensor;

namespace {

struct FixtureRun {
  nlohmann::json cfg;
  std::string dir;
  vggt::AggregatorOutput tokens;
  torch::Tensor images, expected;
};

// The golden fixture's aggregator tokens (every step) and the expected DPT features.
FixtureRun run_fixture_aggregator(const std::string& dir) {
  FixtureRun r;
  r.dir = dir;
  r.cfg = flexmap::testing::read_json(dir + "/config.json");
  auto options = flexmap::testing::options_from_fixture_config(r.cfg);
  options.checkpoint(dir + "/checkpoint.pt");
  vggt::Aggregator agg(options);
  r.images = find_tensor(flexmap::io::read_state_dict(dir + "/inputs.pt"), "images");
  r.tokens = agg(r.images);
  r.expected = find_tensor(flexmap::io::read_state_dict(dir + "/expected.pt"), "dpt_features");
  return r;
}

std::vector<torch::Tensor> fused_layers(const FixtureRun& r) {
  std::vector<torch::Tensor> layers;
  for (const auto id : r.cfg.at("dpt").at("layers").get<std::vector<int64_t>>()) layers.push_back(r.tokens.layer(id));
  return layers;
}

// A fusion with options `fo` and the weights of `src` (same dim_in, patch size 14).
PyramidFusion with_weights_of(const PyramidFusion& src, const FusionOptions& fo, int64_t dim_in) {
  PyramidFusion out(fo, dim_in, 14);
  torch::NoGradGuard ng;
  for (auto& p : out->named_parameters()) p.value().copy_(src->named_parameters()[p.key()]);
  return out;
}

}  // namespace

TEST_CASE("pyramid fusion reproduces the official DPT features of the golden fixture", "[model][fusion][golden]") {
  const std::string dir = flexmap::testing::vggt_fixture_dir();
  const auto r = run_fixture_aggregator(dir);
  auto fo = flexmap::testing::fusion_options_from_fixture_config(r.cfg);
  fo.init_from(dir + "/checkpoint.pt");  // depth_head.* (feature_only: output_conv1 is features -> features)
  PyramidFusion fusion(fo, 2 * r.cfg.at("embed_dim").get<int64_t>(), 14);
  torch::NoGradGuard ng;
  const auto got = fusion(fused_layers(r), r.tokens.patch_start_idx, r.images.size(3), r.images.size(4));
  REQUIRE(got.sizes() == r.expected.sizes());
  const double max_abs = (got - r.expected).abs().max().item<double>();
  const double rel = ((got - r.expected).norm() / r.expected.norm()).item<double>();
  WARN("golden dpt_features " << c10::str(got.sizes()) << ": max |err| = " << max_abs << ", relative = " << rel);
  CHECK(max_abs <= 1e-4);
  CHECK(rel <= 1e-5);
}

TEST_CASE("pyramid fusion init from a VGGT checkpoint skips a depth-sized output_conv1 only", "[model][fusion]") {
  const std::string dir = flexmap::testing::vggt_fixture_dir();
  const auto cfg = flexmap::testing::read_json(dir + "/config.json");
  const int64_t dim_in = 2 * cfg.at("embed_dim").get<int64_t>();
  auto fo = flexmap::testing::fusion_options_from_fixture_config(cfg);
  const auto stored = flexmap::io::read_state_dict(dir + "/checkpoint.pt");
  // A depth head as in the real checkpoint: output_conv1 features -> features / 2.
  flexmap::io::NamedTensors depth;
  for (const auto& [k, t] : stored) {
    if (k.rfind("depth_head.", 0) != 0) continue;
    if (k == "depth_head.scratch.output_conv1.weight") {
      depth.emplace_back(k, torch::randn({t.size(0) / 2, t.size(1), 3, 3}));
    } else if (k == "depth_head.scratch.output_conv1.bias") {
      depth.emplace_back(k, torch::randn({t.size(0) / 2}));
    } else {
      depth.emplace_back(k, t);
    }
  }
  const auto tmp = flexmap::testing::temp_dir("fusion_init");
  flexmap::io::save_state_dict(tmp + "/depth.pt", depth);

  torch::manual_seed(3);
  PyramidFusion fresh(fo, dim_in, 14);
  const auto conv_before = fresh->scratch->output_conv1->weight.clone();
  fresh->load_from_vggt(tmp + "/depth.pt", "depth_head.");
  CHECK(torch::equal(fresh->scratch->output_conv1->weight, conv_before));
  CHECK(torch::equal(fresh->projects[2]->as<torch::nn::Conv2d>()->weight,
                     find_tensor(stored, "depth_head.projects.2.weight")));
  CHECK(torch::equal(fresh->scratch->refinenet1->resConfUnit2->conv1->bias,
                     find_tensor(stored, "depth_head.scratch.refinenet1.resConfUnit2.conv1.bias")));

  // Any other mismatch is an error naming the key.
  flexmap::io::NamedTensors bad = depth;
  for (auto& [k, t] : bad) {
    if (k == "depth_head.projects.1.weight") t = torch::zeros({1, 1, 1, 1});
  }
  flexmap::io::save_state_dict(tmp + "/bad.pt", bad);
  try {
    fresh->load_from_vggt(tmp + "/bad.pt", "depth_head.");
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK(std::string(e.what()).find("projects.1.weight") != std::string::npos);
  }
}

TEST_CASE("pyramid fusion output size follows down_ratio for image sizes of any aspect", "[model][fusion]") {
  torch::manual_seed(0);
  FusionOptions fo;
  fo.features(16).out_channels({8, 16, 16, 16});
  for (const int64_t ratio : {7, 14, 2}) {
    fo.down_ratio(ratio);
    PyramidFusion fusion(fo, 24, 14);
    for (const auto& [h, w] : std::vector<std::pair<int64_t, int64_t>>{{28, 42}, {42, 70}, {56, 28}}) {
      const int64_t ph = h / 14, pw = w / 14, start = 3;
      std::vector<torch::Tensor> layers;
      for (int k = 0; k < 4; ++k) layers.push_back(torch::randn({2, 3, start + ph * pw, 24}));
      const auto out = fusion(layers, start, h, w);
      CHECK(out.sizes() == torch::IntArrayRef({2, 3, 16, ph * 14 / ratio, pw * 14 / ratio}));
      CHECK(out.isfinite().all().item<bool>());
      // Frames are independent: one frame alone gives its slice.
      std::vector<torch::Tensor> one;
      for (const auto& l : layers) one.push_back(l.narrow(1, 1, 1));
      CHECK(torch::allclose(fusion(one, start, h, w), out.narrow(1, 1, 1), 1e-5, 1e-5));
    }
  }
  fo.out_channels({8, 16, 16});
  CHECK_THROWS_AS(PyramidFusion(fo, 24, 14), flexmap::Error);
}

TEST_CASE("DPT position embedding matches hand-computed values", "[model][fusion]") {
  // A 2 x 3 map of a 4:3 image, C = 8: a = 4/3, d = 5/3, span_x = 0.8, span_y = 0.6.
  const auto pe = dpt_pos_embed(8, 2, 3, 300, 400);  // [8, 2, 3]
  REQUIRE(pe.sizes() == torch::IntArrayRef({8, 2, 3}));
  const double x0 = -0.8 * 2.0 / 3.0, y1 = 0.6 * 1.0 / 2.0;  // column 0, row 1
  // channels: [sin(x om0), sin(x om1), cos(x om0), cos(x om1), sin(y om0), sin(y om1), cos(y om0), cos(y om1)],
  // om = [1, 100^(-1/2)] = [1, 0.1]
  const double expect[8] = {std::sin(x0), std::sin(0.1 * x0), std::cos(x0), std::cos(0.1 * x0),
                            std::sin(y1), std::sin(0.1 * y1), std::cos(y1), std::cos(0.1 * y1)};
  for (int c = 0; c < 8; ++c) CHECK(pe[c][1][0].item<double>() == Approx(expect[c]).margin(1e-6));
  CHECK(pe[0][0][1].item<double>() == Approx(0.0).margin(1e-7));  // centre column: x = 0
  CHECK_THROWS_AS(dpt_pos_embed(6, 2, 3, 300, 400), flexmap::Error);
}

TEST_CASE("residual conv unit adds relu of its input as the official in-place ReLU does", "[model][fusion]") {
  torch::manual_seed(1);
  ResidualConvUnit rcu(4);
  const auto x = torch::randn({1, 4, 5, 6});
  const auto expected = torch::relu(x) + rcu->conv2(torch::relu(rcu->conv1(torch::relu(x))));
  CHECK(torch::allclose(rcu(x), expected, 0, 0));
  // Not x + ...: the negative part of x is dropped.
  CHECK(!torch::allclose(rcu(x), x + rcu->conv2(torch::relu(rcu->conv1(torch::relu(x)))), 1e-3, 1e-3));
}

TEST_CASE("refine_at_output_size runs refinenet1's second unit after the resize, same weights", "[model][fusion]") {
  torch::manual_seed(2);
  FusionOptions fo;
  fo.features(16).out_channels({8, 16, 16, 16});
  PyramidFusion official(fo, 24, 14);
  FusionOptions fast = fo;
  fast.at_output_size("refine");
  auto refined = with_weights_of(official, fast, 24);
  const int64_t h = 42, w = 70, start = 2;
  std::vector<torch::Tensor> layers;
  for (int k = 0; k < 4; ++k) layers.push_back(torch::randn({1, 2, start + 3 * 5, 24}));
  const auto out = refined(layers, start, h, w);
  REQUIRE(out.sizes() == torch::IntArrayRef({1, 2, 16, 6, 10}));  // the same output size (stride 7)
  auto& s = *official->scratch;
  const auto ref_official = official(layers, start, h, w);
  CHECK(!torch::allclose(out, ref_official, 1e-3, 1e-3));  // a different function of the same weights
  // Both blocks agree when the resize is the identity (target size = the block's input size).
  const auto x0 = torch::randn({2, 16, 6, 10}), x1 = torch::randn({2, 16, 6, 10});
  CHECK(torch::allclose(s.refinenet1->forward(x0, x1, {6, 10}, true), s.refinenet1->forward(x0, x1, {6, 10}, false),
                        1e-6, 1e-6));
  // resize_first: out_conv(RCU2(resize(x0 + RCU1(x1)))).
  const auto expected =
      s.refinenet1->out_conv(s.refinenet1->resConfUnit2(resize_bilinear(x0 + s.refinenet1->resConfUnit1(x1), {3, 5})));
  CHECK(torch::allclose(s.refinenet1->forward(x0, x1, {3, 5}, true), expected, 0, 0));
}

TEST_CASE("fuse_at_output_size fuses the finest level at the output size, same weights", "[model][fusion]") {
  torch::manual_seed(3);
  FusionOptions fo;
  fo.features(16).out_channels({8, 16, 16, 16}).at_output_size("refine");
  PyramidFusion refined(fo, 24, 14);
  FusionOptions fast = fo;
  fast.at_output_size("fuse");
  auto fused = with_weights_of(refined, fast, 24);
  const int64_t h = 42, w = 70, start = 2, ph = 3, pw = 5;
  std::vector<torch::Tensor> layers;
  for (int k = 0; k < 4; ++k) layers.push_back(torch::randn({1, 2, start + ph * pw, 24}));
  const auto out = fused(layers, start, h, w);
  REQUIRE(out.sizes() == torch::IntArrayRef({1, 2, 16, 6, 10}));           // the same output size (stride 7)
  CHECK(!torch::allclose(out, refined(layers, start, h, w), 1e-3, 1e-3));  // a different function

  // The hand-written path: level 0 (x4 -> 12 x 20) resized to the output size 6 x 10 before
  // layer1_rn; refinenet2 resizes to 6 x 10; refinenet1 runs there (its resizes are identities).
  std::vector<torch::Tensor> lv;
  for (int64_t k = 0; k < 4; ++k) {
    auto x = fused->norm(layers[k].narrow(2, start, ph * pw).reshape({2, ph * pw, 24}));
    x = x.permute({0, 2, 1}).reshape({2, 24, ph, pw});
    x = add_dpt_pos_embed(fused->projects[k]->as<torch::nn::Conv2d>()->forward(x), h, w);
    if (k == 0) x = fused->resize_layers[0]->as<torch::nn::ConvTranspose2d>()->forward(x);
    if (k == 1) x = fused->resize_layers[1]->as<torch::nn::ConvTranspose2d>()->forward(x);
    if (k == 3) x = fused->resize_layers[3]->as<torch::nn::Conv2d>()->forward(x);
    lv.push_back(x);
  }
  REQUIRE(lv[0].sizes() == torch::IntArrayRef({2, 8, 12, 20}));
  auto& s = *fused->scratch;
  const auto l1 = s.layer1_rn(resize_bilinear(lv[0], {6, 10})), l2 = s.layer2_rn(lv[1]);
  const auto l3 = s.layer3_rn(lv[2]), l4 = s.layer4_rn(lv[3]);
  auto x = s.refinenet4->forward(l4, torch::Tensor(), {l3.size(2), l3.size(3)});
  x = s.refinenet3->forward(x, l3, {l2.size(2), l2.size(3)});
  x = s.refinenet2->forward(x, l2, {6, 10});
  x = s.refinenet1->out_conv(s.refinenet1->resConfUnit2(x + s.refinenet1->resConfUnit1(l1)));
  x = add_dpt_pos_embed(s.output_conv1(x), h, w);
  CHECK(torch::allclose(out, x.view({1, 2, 16, 6, 10}), 1e-6, 1e-6));
}
