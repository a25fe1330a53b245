#include <torch/torch.h>

#include <cmath>
#include <set>
#include <string>

#include "flexmap/core/error.h"
#include "flexmap/model/decoder/decoder.h"
#include "support/catch.h"

using namespace flexmap::model;

namespace {

constexpr int64_t kDim = 16, kCameraDim = 12;

DecoderOptions tiny(bool camera_aware) {
  return DecoderOptions()
      .camera_aware(camera_aware)
      .num_layers(2)
      .num_instances(3)
      .num_points(4)
      .num_classes(3)
      .num_heads(4)
      .num_sampling_points(2)
      .ffn_dims(32)
      .dropout(0.1);
}

std::set<std::string> names(torch::nn::Module& m) {
  std::set<std::string> out;
  for (const auto& item : m.named_parameters()) out.insert(item.key());
  return out;
}

double max_abs(const torch::Tensor& t) { return t.abs().max().item<double>(); }

}  // namespace

TEST_CASE("decoder output shapes for several batch, view and map sizes with one module", "[model][decoder]") {
  torch::manual_seed(0);
  CameraAwareDecoder dec(tiny(true), kDim, kCameraDim);
  dec->eval();
  for (const auto& [b, s, h, w] : std::vector<std::array<int64_t, 4>>{{1, 1, 4, 6}, {2, 3, 5, 7}, {1, 4, 8, 3}}) {
    const auto out = dec(torch::randn({b, s, kDim, h, w}), torch::randn({b, s, kCameraDim}));
    CHECK(out.logits.sizes() == torch::IntArrayRef({2, b, s, 3, 3}));
    CHECK(out.points.sizes() == torch::IntArrayRef({2, b, s, 3, 4, 2}));
    CHECK(out.references.sizes() == torch::IntArrayRef({2, b, s, 12, 2}));
    CHECK(torch::isfinite(out.logits).all().item<bool>());
    CHECK(torch::isfinite(out.points).all().item<bool>());
    CHECK(out.points.min().item<double>() >= 0);
    CHECK(out.points.max().item<double>() <= 1);
    CHECK(out.references.min().item<double>() >= 0);
    CHECK(out.references.max().item<double>() <= 1);
    // refinement starts as the identity: every layer's reference equals r_0
    CHECK(max_abs(out.references - out.references[0]) <= 1e-5);
  }
}

TEST_CASE("decoder depends on the camera tokens only when camera_aware", "[model][decoder]") {
  for (const bool aware : {true, false}) {
    torch::manual_seed(1);
    CameraAwareDecoder dec(tiny(aware), kDim, kCameraDim);
    dec->eval();
    const auto features = torch::randn({2, 2, kDim, 5, 6});
    const auto a = dec(features, torch::randn({2, 2, kCameraDim}));
    const auto b = dec(features, torch::randn({2, 2, kCameraDim}));
    if (aware) {
      CHECK(max_abs(a.points - b.points) > 1e-4);
      CHECK(max_abs(a.logits - b.logits) > 1e-4);
      CHECK_THROWS_AS(dec(features, torch::Tensor()), flexmap::Error);
      CHECK_THROWS_AS(dec(features, torch::randn({2, 2, kCameraDim + 1})), flexmap::Error);
    } else {
      CHECK(max_abs(a.points - b.points) == 0);
      CHECK(max_abs(a.logits - b.logits) == 0);
      CHECK(max_abs(a.references - b.references) == 0);
      const auto c = dec(features, torch::Tensor());
      CHECK(max_abs(a.points - c.points) == 0);
    }
    CHECK_THROWS_AS(dec(torch::randn({2, 2, kDim + 1, 5, 6}), torch::randn({2, 2, kCameraDim})), flexmap::Error);
    CHECK_THROWS_AS(dec(torch::randn({2, kDim, 5, 6}), torch::randn({2, 2, kCameraDim})), flexmap::Error);
  }
}

TEST_CASE("decoder parameter sets differ exactly by the camera-aware parts", "[model][decoder]") {
  CameraAwareDecoder aware(tiny(true), kDim, kCameraDim);
  CameraAwareDecoder blind(tiny(false), kDim, kCameraDim);
  const auto a = names(*aware), b = names(*blind);
  std::set<std::string> extra = {"camera_proj.weight", "camera_proj.bias"};
  for (int l = 0; l < 2; ++l) {
    extra.insert("layers." + std::to_string(l) + ".cross_attn.temperature.weight");
    extra.insert("layers." + std::to_string(l) + ".cross_attn.temperature.bias");
  }
  std::set<std::string> a_minus_extra;
  for (const auto& n : a) {
    if (!extra.count(n)) a_minus_extra.insert(n);
  }
  CHECK(a_minus_extra == b);
  for (const auto& n : extra) CHECK(a.count(n) == 1);
  for (const auto* key : {"instance_embed.weight", "point_embed.weight", "reference.weight", "ref_branches.0.weight",
                          "cls_branches.1.6.bias", "reg_branches.0.4.weight", "layers.1.self_attn.in_proj_weight",
                          "layers.0.cross_attn.value_proj.weight"}) {
    CHECK(a.count(key) == 1);
  }
  auto pa = aware->named_parameters(), pb = blind->named_parameters();
  CHECK(pa["reference.weight"].sizes() == torch::IntArrayRef({2, 2 * kDim}));
  CHECK(pb["reference.weight"].sizes() == torch::IntArrayRef({2, kDim}));
  CHECK(pa["ref_branches.0.weight"].sizes() == torch::IntArrayRef({2, 2 * kDim}));
  CHECK(pb["ref_branches.0.weight"].sizes() == torch::IntArrayRef({2, kDim}));
  CHECK(pa["layers.0.cross_attn.sampling_offsets.weight"].sizes() == torch::IntArrayRef({16, 2 * kDim}));
  CHECK(pb["layers.0.cross_attn.sampling_offsets.weight"].sizes() == torch::IntArrayRef({16, kDim}));
  CHECK(pa["camera_proj.weight"].sizes() == torch::IntArrayRef({kDim, kCameraDim}));
  CHECK(pa["instance_embed.weight"].sizes() == torch::IntArrayRef({3, kDim}));
  CHECK(pa["point_embed.weight"].sizes() == torch::IntArrayRef({4, kDim}));
  CHECK_THROWS_AS(CameraAwareDecoder(tiny(true), 18, kCameraDim), flexmap::Error);
}

TEST_CASE("decoder initial classification probability is the prior", "[model][decoder]") {
  torch::manual_seed(2);
  const auto opts = DecoderOptions().num_layers(3).num_instances(30).num_points(20).num_heads(4).ffn_dims(128);
  CameraAwareDecoder dec(opts, 64, 32);
  dec->eval();
  torch::NoGradGuard no_grad;
  const auto out = dec(torch::zeros({1, 2, 64, 4, 7}), torch::randn({1, 2, 32}));
  for (int64_t l = 0; l < 3; ++l) {
    const double p = torch::sigmoid(out.logits[l]).mean().item<double>();
    CHECK(std::abs(p - 0.01) <= 0.005);
  }
}

TEST_CASE("every decoder parameter gets a finite gradient from logits and points", "[model][decoder]") {
  for (const bool aware : {true, false}) {
    torch::manual_seed(3);
    CameraAwareDecoder dec(tiny(aware), kDim, kCameraDim);
    dec->train();
    const auto out = dec(torch::randn({1, 2, kDim, 4, 5}), torch::randn({1, 2, kCameraDim}));
    (out.logits.sum() + out.points.sum()).backward();
    for (const auto& item : dec->named_parameters()) {
      const auto& g = item.value().grad();
      INFO(item.key());
      REQUIRE(g.defined());
      CHECK(torch::isfinite(g).all().item<bool>());
      // Zero-initialised projections (offsets, weights, refinement) still get a gradient; only
      // tau's is exactly zero at init, since the attention logits a start at 0 (a / tau = 0).
      if (item.key().find("cross_attn.temperature.") != std::string::npos) {
        CHECK(max_abs(g) == 0);
      } else {
        CHECK(max_abs(g) > 0);
      }
    }
    // L = 2 layers: one refinement branch (between the layers), none after the last.
    CHECK(dec->named_parameters().contains("ref_branches.0.weight"));
    CHECK_FALSE(dec->named_parameters().contains("ref_branches.1.weight"));
  }
}

TEST_CASE("decoder views are independent: one view alone equals its slice of the batch", "[model][decoder]") {
  torch::manual_seed(4);
  CameraAwareDecoder dec(tiny(true), kDim, kCameraDim);
  dec->eval();
  const auto features = torch::randn({2, 3, kDim, 5, 6}), cams = torch::randn({2, 3, kCameraDim});
  const auto all = dec(features, cams);
  const auto one = dec(features.slice(0, 1, 2).slice(1, 2, 3), cams.slice(0, 1, 2).slice(1, 2, 3));
  CHECK(max_abs(one.logits.select(1, 0).select(1, 0) - all.logits.select(1, 1).select(1, 2)) <= 1e-5);
  CHECK(max_abs(one.points.select(1, 0).select(1, 0) - all.points.select(1, 1).select(1, 2)) <= 1e-5);
  CHECK(max_abs(one.references.select(1, 0).select(1, 0) - all.references.select(1, 1).select(1, 2)) <= 1e-5);
}

TEST_CASE("decoder is deterministic: same seed, same outputs in eval mode", "[model][decoder]") {
  const auto features = torch::randn({1, 2, kDim, 4, 4}), cams = torch::randn({1, 2, kCameraDim});
  torch::manual_seed(5);
  CameraAwareDecoder a(tiny(true), kDim, kCameraDim);
  torch::manual_seed(5);
  CameraAwareDecoder b(tiny(true), kDim, kCameraDim);
  a->eval();
  b->eval();
  const auto oa = a(features, cams), ob = b(features, cams), oa2 = a(features, cams);
  CHECK(max_abs(oa.logits - ob.logits) == 0);
  CHECK(max_abs(oa.points - ob.points) == 0);
  CHECK(max_abs(oa.references - ob.references) == 0);
  CHECK(max_abs(oa.points - oa2.points) == 0);
  // dropout 0.1 is active in training mode
  a->train();
  CHECK(max_abs(a(features, cams).points - oa.points) > 0);
}
