#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/model/vggt/patch_embed.h"
#include "support/catch.h"

using namespace flexmap::model;
using namespace flexmap::model::vggt;

namespace {
AggregatorOptions small() {
  AggregatorOptions o;
  o.img_size(56).embed_dim(32).num_register_tokens(3);
  o.patch_embed().depth(1).num_heads(2);
  return o;
}
}  // namespace

TEST_CASE("patch embed: keys and token count", "[model][patch_embed]") {
  DinoPatchEmbed pe(small());
  const auto p = pe->named_parameters();
  for (const auto* key : {"cls_token", "pos_embed", "register_tokens", "mask_token", "patch_embed.proj.weight",
                          "patch_embed.proj.bias", "blocks.0.attn.qkv.weight", "blocks.0.ls1.gamma", "norm.weight"}) {
    CHECK(p.contains(key));
  }
  CHECK(p["pos_embed"].sizes() == torch::IntArrayRef({1, 17, 32}));
  CHECK_FALSE(p.contains("blocks.0.attn.q_norm.weight"));
  const auto out = pe(torch::randn({2, 3, 42, 70}));
  CHECK(out.sizes() == torch::IntArrayRef({2, 15, 32}));
}

TEST_CASE("patch embed: pos_embed kept for the square training grid, resized bicubic+antialias otherwise",
          "[model][patch_embed]") {
  DinoPatchEmbed pe(small());
  CHECK(pe->interpolate_pos_encoding(4, 4, true).is_same(pe->pos_embed));
  const auto resized = pe->interpolate_pos_encoding(3, 5, false);
  REQUIRE(resized.sizes() == torch::IntArrayRef({1, 16, 32}));
  CHECK(torch::equal(resized.narrow(1, 0, 1), pe->pos_embed.narrow(1, 0, 1)));  // cls slot untouched
  const auto grid = pe->pos_embed.narrow(1, 1, 16).reshape({1, 4, 4, 32}).permute({0, 3, 1, 2});
  const auto expected = at::_upsample_bicubic2d_aa(grid, {3, 5}, false, /*scales_h=*/{}, /*scales_w=*/{});
  CHECK(torch::allclose(resized.narrow(1, 1, 15), expected.permute({0, 2, 3, 1}).reshape({1, 15, 32})));
}

TEST_CASE("patch embed rejects sizes that are not multiples of the patch", "[model][patch_embed]") {
  DinoPatchEmbed pe(small());
  CHECK_THROWS_AS(pe(torch::randn({1, 3, 40, 70})), flexmap::Error);
}
