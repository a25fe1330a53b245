#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/vggt/aggregator.h"
#include "support/catch.h"
#include "support/vggt_fixture.h"

using namespace flexmap;
using namespace flexmap::model;
using namespace flexmap::model::vggt;
using flexmap::io::NamedTensors;

using flexmap::testing::find_tensor;

TEST_CASE("aggregator reproduces the official VGGT golden fixture", "[model][aggregator][golden]") {
  const std::string dir = flexmap::testing::vggt_fixture_dir();
  const auto cfg = flexmap::testing::read_json(dir + "/config.json");
  auto options = flexmap::testing::options_from_fixture_config(cfg);
  options.checkpoint(dir + "/checkpoint.pt");
  Aggregator agg(options);  // strict load of every aggregator.* key

  const auto images = find_tensor(flexmap::io::read_state_dict(dir + "/inputs.pt"), "images");
  REQUIRE(images.sizes() == torch::IntArrayRef({cfg["B"].get<int64_t>(), cfg["S"].get<int64_t>(), 3,
                                                cfg["H"].get<int64_t>(), cfg["W"].get<int64_t>()}));
  const auto expected = flexmap::io::read_state_dict(dir + "/expected.pt");
  const auto out = agg(images);
  CHECK(out.patch_start_idx == find_tensor(expected, "patch_start_idx").item<int64_t>());
  for (int64_t i = 0; i < options.depth(); ++i) {
    const auto ref = find_tensor(expected, "layer_" + std::to_string(i));
    const auto& got = out.layer(i);
    REQUIRE(got.sizes() == ref.sizes());
    const double max_abs = (got - ref).abs().max().item<double>();
    const double rel = ((got - ref).norm() / ref.norm()).item<double>();
    INFO("layer_" << i << ": max |err| " << max_abs << ", relative " << rel);
    WARN("golden layer_" << i << ": max |err| = " << max_abs << ", relative = " << rel);
    CHECK(max_abs <= 1e-4);
    CHECK(rel <= 1e-5);
  }
  // The camera tokens are token 0 of the last step.
  CHECK(torch::equal(out.camera_tokens, out.layer(options.depth() - 1).select(2, 0)));
}

TEST_CASE("aggregator shapes for S in {1, 2, 5} and only the requested layers", "[model][aggregator]") {
  torch::manual_seed(0);
  const auto o = flexmap::testing::tiny_options();  // out_layers {0, 2}
  Aggregator agg(o);
  for (const int64_t s : {1, 2, 5}) {
    const auto images = torch::rand({2, s, 3, 28, 42});
    const auto out = agg(images);
    const int64_t p = 1 + o.num_register_tokens() + 2 * 3;
    REQUIRE(out.layers.size() == 2);
    CHECK(out.layer_ids == std::vector<int64_t>{0, 2});
    for (const auto& t : out.layers) CHECK(t.sizes() == torch::IntArrayRef({2, s, p, 2 * o.embed_dim()}));
    CHECK(out.camera_tokens.sizes() == torch::IntArrayRef({2, s, 2 * o.embed_dim()}));
    CHECK(out.patch_start_idx == 1 + o.num_register_tokens());
    CHECK_THROWS_AS(out.layer(1), flexmap::Error);
    // Sequences of a batch do not interact.
    const auto single = agg(images.narrow(0, 1, 1));
    CHECK(torch::allclose(single.layers[1], out.layers[1].narrow(0, 1, 1), 1e-5, 1e-5));
  }
}

TEST_CASE("aggregator: first frame uses token slot 0, later frames slot 1", "[model][aggregator]") {
  torch::manual_seed(1);
  Aggregator agg(flexmap::testing::tiny_options());
  {
    torch::NoGradGuard ng;
    agg->camera_token.narrow(1, 1, 1).fill_(5.0);  // only frames s >= 1 see this
  }
  const auto one = torch::rand({1, 1, 3, 28, 28});
  const auto two = torch::cat({one, one}, 1);
  const auto out = agg(two);
  // Frame blocks see one frame at a time: step 0's frame half of frame 0 is the same as for S = 1.
  const auto alone = agg(one);
  const int64_t c = agg->options.embed_dim();
  CHECK(torch::allclose(out.layers[0].select(1, 0).narrow(-1, 0, c), alone.layers[0].select(1, 0).narrow(-1, 0, c),
                        1e-5, 1e-6));
  CHECK_FALSE(torch::allclose(out.layers[0].select(1, 1).narrow(-1, 0, c), out.layers[0].select(1, 0).narrow(-1, 0, c),
                              1e-3, 1e-3));
}

TEST_CASE("aggregator: reference frame r equals moving frame r to the front (VGGT's frame 0)", "[model][aggregator]") {
  torch::manual_seed(2);
  Aggregator agg(flexmap::testing::tiny_options());  // out_layers {0, 2}
  {
    torch::NoGradGuard ng;  // slot 0 unlike slot 1 (the random init makes both about 1e-6)
    agg->camera_token.narrow(1, 0, 1).normal_();
    agg->register_token.narrow(1, 0, 1).normal_();
  }
  const int64_t s = 5;
  const auto images = torch::rand({2, s, 3, 28, 42});
  for (const int64_t r : {0, 3, 4}) {
    INFO("reference frame " << r);
    // The official order: frame r first, the others after it in their order.
    std::vector<int64_t> order = {r};
    for (int64_t i = 0; i < s; ++i)
      if (i != r) order.push_back(i);
    const auto index = torch::tensor(order, torch::kInt64);
    const auto official = agg(images.index_select(1, index));
    const auto ours = agg->forward_layers(images, agg->options.out_layers(), r);
    for (size_t k = 0; k < ours.layers.size(); ++k) {
      // Back to input order: position i of `official` holds frame order[i].
      const auto back = torch::empty_like(official.layers[k]).index_copy_(1, index, official.layers[k]);
      CHECK((ours.layers[k] - back).abs().max().item<double>() <= 1e-5);
    }
    const auto cam = torch::empty_like(official.camera_tokens).index_copy_(1, index, official.camera_tokens);
    CHECK((ours.camera_tokens - cam).abs().max().item<double>() <= 1e-5);
  }
  // Another reference frame changes the result.
  const auto a = agg->forward_layers(images, {2}, 0), b = agg->forward_layers(images, {2}, 3);
  CHECK((a.layers[0] - b.layers[0]).abs().max().item<double>() > 1e-3);
  CHECK_THROWS_AS(agg->forward_layers(images, {2}, s), flexmap::Error);
}

TEST_CASE("aggregator frozen mode: no grad, eval kept and unfrozen trains", "[model][aggregator]") {
  auto o = flexmap::testing::tiny_options();
  Aggregator frozen(o);
  for (const auto& p : frozen->parameters()) CHECK_FALSE(p.requires_grad());
  frozen->train();
  CHECK_FALSE(frozen->is_training());
  const auto out = frozen(torch::rand({1, 2, 3, 28, 28}));
  CHECK_FALSE(out.layers[0].requires_grad());

  o.frozen(false);
  Aggregator trainable(o);
  trainable->train();
  CHECK(trainable->is_training());
  const auto out2 = trainable(torch::rand({1, 2, 3, 28, 28}));
  CHECK(out2.layers[0].requires_grad());
}

TEST_CASE("aggregator rejects bad inputs", "[model][aggregator]") {
  Aggregator agg(flexmap::testing::tiny_options());
  CHECK_THROWS_AS(agg(torch::rand({2, 3, 28, 28})), flexmap::Error);
  CHECK_THROWS_AS(agg(torch::rand({1, 1, 3, 30, 28})), flexmap::Error);
  CHECK_THROWS_AS(agg->forward_layers(torch::rand({1, 1, 3, 28, 28}), {7}), flexmap::Error);
}

TEST_CASE("aggregator keys equal the official names and strict load reports every problem", "[model][aggregator]") {
  const auto o = flexmap::testing::tiny_options();
  Aggregator agg(o);
  const auto p = agg->named_parameters();
  for (const auto* key : {"camera_token", "register_token", "patch_embed.cls_token", "patch_embed.register_tokens",
                          "patch_embed.blocks.0.attn.qkv.weight", "frame_blocks.2.attn.q_norm.weight",
                          "global_blocks.0.attn.k_norm.bias", "global_blocks.2.ls2.gamma"}) {
    CHECK(p.contains(key));
  }
  const std::string dir = flexmap::testing::temp_dir("aggregator_strict");
  io::NamedTensors tensors;
  for (const auto& kv : p) {
    if (kv.key() == "camera_token") continue;  // missing
    auto t = kv.value().detach();
    if (kv.key() == "register_token") t = torch::zeros({1, 2, 7, o.embed_dim()});  // mismatched
    tensors.emplace_back("aggregator." + kv.key(), t);
  }
  tensors.emplace_back("aggregator.frame_blocks.9.norm1.weight", torch::zeros({4}));  // unexpected
  tensors.emplace_back("camera_head.trunk.0.weight", torch::zeros({4}));              // other head: ignored
  const std::string path = dir + "/model.pt";
  flexmap::io::save_state_dict(path, tensors);
  try {
    agg->load_checkpoint(path);
    FAIL("strict load did not throw");
  } catch (const flexmap::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find(path) != std::string::npos);
    CHECK(msg.find("aggregator.camera_token") != std::string::npos);
    CHECK(msg.find("aggregator.register_token") != std::string::npos);
    CHECK(msg.find("aggregator.frame_blocks.9.norm1.weight") != std::string::npos);
    CHECK(msg.find("camera_head") == std::string::npos);
  }
  agg->load_checkpoint(path, "aggregator.", /*strict=*/false);  // loads what matches
}
