#include <torch/torch.h>

#include <set>

#include "flexmap/core/error.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/model/flexmap.h"
#include "support/catch.h"
#include "support/vggt_fixture.h"

using namespace flexmap::model;

namespace {

// Every part at a test size: 2-layer enhancer with window 5, 2-layer decoder.
ModelOptions small_options() {
  ModelOptions o;
  o.geometry(flexmap::testing::tiny_options());
  o.geometry().out_layers({0, 1, 2, 2});
  o.fusion().features(16).out_channels({8, 16, 16, 16}).down_ratio(7);
  o.enhancer().num_layers(2).num_heads(2).window(5).ffn_dims(32);
  o.decoder().num_layers(2).num_instances(4).num_points(5).num_heads(2).num_sampling_points(2).ffn_dims(32).dropout(
      0.0);
  return o;
}

std::set<std::string> names(const torch::nn::Module& m) {
  std::set<std::string> out;
  for (const auto& p : m.named_parameters()) out.insert(p.key());
  return out;
}

bool any_with_prefix(const std::set<std::string>& keys, const std::string& prefix) {
  for (const auto& k : keys) {
    if (k.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("FlexMap output shapes for every (V, T) with one module", "[model][flexmap]") {
  torch::manual_seed(0);
  const auto o = small_options();
  FlexMap model(o);
  model->eval();
  torch::NoGradGuard ng;
  const int64_t l = 2, n = 4, p = 5;
  // 42 x 84: a 3 x 6 patch grid -> 6 x 12 feature map, not a multiple of the window 5.
  for (const auto& [v, t] : std::vector<std::pair<int64_t, int64_t>>{{1, 1}, {1, 4}, {2, 3}, {6, 2}}) {
    INFO("V = " << v << ", T = " << t);
    const int64_t s = v * t;
    const auto ids = time_major_ids(v, t);
    const auto out = model(torch::rand({2, s, 3, 42, 84}), ids.stream_ids, ids.time_ids);
    CHECK(out.logits.sizes() == torch::IntArrayRef({l, 2, s, n, 3}));
    CHECK(out.points.sizes() == torch::IntArrayRef({l, 2, s, n, p, 2}));
    CHECK(out.logits.isfinite().all().item<bool>());
    CHECK(out.points.min().item<double>() >= 0.0);
    CHECK(out.points.max().item<double>() <= 1.0);
  }
}

TEST_CASE("FlexMap's VGGT reference frame is the current frame of the first camera, wherever it sits",
          "[model][flexmap]") {
  for (const auto& [v, t] : std::vector<std::pair<int64_t, int64_t>>{{1, 1}, {1, 4}, {2, 3}, {6, 2}, {7, 1}}) {
    CHECK(reference_frame(time_major_ids(v, t).time_ids) == (t - 1) * v);
  }
  CHECK(reference_frame(torch::tensor({1, 0, 1, 0}, torch::kInt64)) == 0);
  torch::manual_seed(3);
  FlexMap model(small_options());
  model->eval();
  torch::NoGradGuard ng;
  model->aggregator->camera_token.narrow(1, 0, 1).normal_();  // slot 0 unlike slot 1 (both ~1e-6 at init)
  // V = 2, T = 2 time-major (reference frame 2), and the same frames with the latest ones first:
  // the reference is still the frame of (stream 0, latest time), so the outputs are the same frames'
  // outputs. Were frame 0 of the input the reference, they would differ.
  const auto ids = time_major_ids(2, 2);
  const auto images = torch::rand({1, 4, 3, 42, 84});
  const auto order = torch::tensor({2, 3, 0, 1}, torch::kInt64);
  const auto a = model(images, ids.stream_ids, ids.time_ids);
  const auto b =
      model(images.index_select(1, order), ids.stream_ids.index_select(0, order), ids.time_ids.index_select(0, order));
  CHECK((a.points.index_select(2, order) - b.points).abs().max().item<double>() <= 1e-5);
  CHECK((a.logits.index_select(2, order) - b.logits).abs().max().item<double>() <= 1e-4);
  // With frame 0 (the oldest frame of stream 0) as VGGT's reference the result is another one.
  const auto c = model->aggregator->forward_layers(images, model->options.geometry().out_layers(), 0);
  const auto d = model->aggregator->forward_layers(images, model->options.geometry().out_layers(), 2);
  CHECK((c.layers[0] - d.layers[0]).abs().max().item<double>() > 1e-3);
}

TEST_CASE("FlexMap rejects malformed inputs with a clear error", "[model][flexmap]") {
  torch::manual_seed(0);
  FlexMap model(small_options());
  const auto ids = time_major_ids(2, 1);
  CHECK_THROWS_AS(model(torch::rand({1, 2, 3, 40, 84}), ids.stream_ids, ids.time_ids), flexmap::Error);  // 40 % 14
  CHECK_THROWS_AS(model(torch::rand({1, 3, 3, 42, 84}), ids.stream_ids, ids.time_ids), flexmap::Error);  // S mismatch
  CHECK_THROWS_AS(model(torch::rand({2, 3, 42, 84}), ids.stream_ids, ids.time_ids), flexmap::Error);     // 4-D
  CHECK_THROWS_AS(model(torch::rand({1, 2, 3, 42, 84}), ids.stream_ids.to(torch::kFloat32), ids.time_ids),
                  flexmap::Error);
}

TEST_CASE("FlexMap frozen backbone gets no gradient, every trainable parameter a finite one", "[model][flexmap]") {
  torch::manual_seed(1);
  auto o = small_options();
  o.geometry().frozen(true);
  FlexMap model(o);
  model->train();
  CHECK(!model->aggregator->is_training());  // a frozen backbone stays in eval mode
  CHECK(model->frozen_parameters().size() == model->aggregator->parameters().size());
  CHECK(model->trainable_parameters().size() + model->frozen_parameters().size() == model->parameters().size());
  const auto ids = time_major_ids(2, 2);
  const auto out = model(torch::rand({1, 4, 3, 42, 84}), ids.stream_ids, ids.time_ids);
  (out.logits.sum() + out.points.sum()).backward();
  for (const auto& p : model->aggregator->parameters()) CHECK(!p.grad().defined());
  int64_t missing = 0, non_finite = 0;
  for (const auto& kv : model->named_parameters()) {
    if (!kv.value().requires_grad()) continue;
    if (!kv.value().grad().defined()) {
      ++missing;
      WARN("no gradient: " << kv.key());
    } else if (!kv.value().grad().isfinite().all().item<bool>()) {
      ++non_finite;
    }
  }
  CHECK(missing == 0);
  CHECK(non_finite == 0);
}

TEST_CASE("FlexMap unfrozen tiny backbone trains end to end", "[model][flexmap]") {
  torch::manual_seed(2);
  auto o = small_options();
  o.geometry().frozen(false);
  FlexMap model(o);
  CHECK(model->frozen_parameters().empty());
  const auto ids = time_major_ids(1, 2);
  const auto out = model(torch::rand({1, 2, 3, 42, 84}), ids.stream_ids, ids.time_ids);
  (out.logits.sum() + out.points.sum()).backward();
  const auto& pe = model->aggregator->patch_embed->pos_embed;
  REQUIRE(pe.grad().defined());
  CHECK(pe.grad().isfinite().all().item<bool>());
  CHECK(pe.grad().abs().sum().item<double>() > 0);
}

TEST_CASE("FlexMap ablation switches change the parameter set as specified", "[model][flexmap]") {
  torch::manual_seed(0);
  const auto o = small_options();
  const auto full = names(*FlexMap(o));
  CHECK(any_with_prefix(full, "enhancer."));
  CHECK(any_with_prefix(full, "decoder.camera_proj."));
  auto a = o;
  a.enhancer().enabled(false);  // ablation A
  const auto no_enhancer = names(*FlexMap(a));
  CHECK(!any_with_prefix(no_enhancer, "enhancer."));
  std::set<std::string> full_minus_enhancer;
  for (const auto& k : full) {
    if (k.rfind("enhancer.", 0) != 0) full_minus_enhancer.insert(k);
  }
  CHECK(no_enhancer == full_minus_enhancer);
  auto b = o;
  b.decoder().camera_aware(false);  // ablation B
  FlexMap blind(b);
  const auto no_camera = names(*blind);
  CHECK(!any_with_prefix(no_camera, "decoder.camera_proj."));
  CHECK(no_camera.size() < full.size());
  // Without camera awareness the decoder never reads the camera token: the same images with a
  // different first-frame token slot give the same output only through the features, so check the
  // decoder directly.
  torch::NoGradGuard ng;
  const auto feats = torch::randn({1, 2, 16, 6, 12});
  const auto d1 = blind->decoder(feats, torch::randn({1, 2, 64}));
  const auto d2 = blind->decoder(feats, torch::randn({1, 2, 64}));
  CHECK(torch::equal(d1.points, d2.points));
}

TEST_CASE("FlexMap is deterministic for a seed", "[model][flexmap]") {
  const auto o = small_options();
  const auto ids = time_major_ids(2, 2);
  torch::manual_seed(7);
  const auto images = torch::rand({1, 4, 3, 42, 84});
  auto run = [&](uint64_t seed) {
    torch::manual_seed(seed);
    FlexMap model(o);
    model->eval();
    torch::NoGradGuard ng;
    return model(images, ids.stream_ids, ids.time_ids);
  };
  const auto a = run(5), b = run(5), c = run(6);
  CHECK(torch::equal(a.logits, b.logits));
  CHECK(torch::equal(a.points, b.points));
  CHECK(!torch::equal(a.points, c.points));
}

TEST_CASE("FlexMap tiny preset from the shipped config runs six views at its image size", "[model][flexmap]") {
  const auto cfg = flexmap::experiment::load_experiment_config("configs/smoke.yaml");
  const auto& mo = cfg.options.model();
  torch::manual_seed(0);
  FlexMap model(mo);
  model->eval();
  torch::NoGradGuard ng;
  const auto ids = time_major_ids(6, 1);
  const auto& size = cfg.options.data().image_size();  // [84, 294]
  const auto out = model(torch::rand({1, 6, 3, size[0], size[1]}), ids.stream_ids, ids.time_ids);
  CHECK(out.points.sizes() == torch::IntArrayRef({mo.decoder().num_layers(), 1, 6, mo.decoder().num_instances(),
                                                  mo.decoder().num_points(), 2}));
}

TEST_CASE("FlexMap auxiliary pv_seg head: keys, training-only output, gradients", "[model][flexmap]") {
  torch::manual_seed(0);
  auto o = small_options();
  const auto plain = names(*FlexMap(o));
  CHECK(!any_with_prefix(plain, "aux_pv_seg."));
  o.aux_seg().pv_seg(true).num_classes(3);
  FlexMap model(o);
  const auto with_head = names(*model);
  // Exactly the head's keys are added: Conv3x3 without bias (0.weight), Conv1x1 (2.weight, 2.bias).
  std::set<std::string> added;
  for (const auto& k : with_head) {
    if (plain.count(k) == 0) added.insert(k);
  }
  CHECK(added == std::set<std::string>{"aux_pv_seg.0.weight", "aux_pv_seg.2.weight", "aux_pv_seg.2.bias"});
  const auto images = torch::rand({1, 2, 3, 42, 84});
  const auto ids = time_major_ids(2, 1);
  model->train();
  const auto out = model->forward(images, ids.stream_ids, ids.time_ids);
  REQUIRE(out.pv_seg.defined());
  const auto hw = model->fusion->output_size(42, 84);
  CHECK(out.pv_seg.sizes().vec() == std::vector<int64_t>{1, 2, 3, hw[0], hw[1]});
  out.pv_seg.sum().backward();
  // The segmentation gradient reaches the features the decoder samples, back to the fusion.
  for (const auto& p : model->named_parameters()) {
    if (p.key().rfind("fusion.scratch.output_conv1", 0) == 0 || p.key().rfind("aux_pv_seg.", 0) == 0) {
      INFO(p.key());
      REQUIRE(p.value().grad().defined());
      CHECK(p.value().grad().abs().sum().item<double>() > 0);
    }
  }
  model->eval();
  torch::NoGradGuard ng;
  CHECK(!model->forward(images, ids.stream_ids, ids.time_ids).pv_seg.defined());
  // Config rules: a class count of neither 1 nor decoder.num_classes, and a pv_seg loss without
  // the head, are config errors naming the key.
  CHECK_THROWS_WITH(flexmap::experiment::load_experiment_config(
                        "configs/smoke.yaml", {"model.aux_seg.pv_seg=true", "model.aux_seg.num_classes=2"}),
                    Catch::Contains("aux_seg.num_classes"));
  CHECK_THROWS_WITH(flexmap::experiment::load_experiment_config(
                        "configs/smoke.yaml", {"model.aux_seg.pv_seg=false", "train.loss.pv_seg_weight=1"}),
                    Catch::Contains("train.loss.pv_seg_weight"));
}

TEST_CASE("FlexMap activation checkpointing: the same outputs and gradients, dropout included", "[model][flexmap]") {
  auto o = small_options();
  o.decoder().dropout(0.2);
  o.enhancer().dropout(0.2);
  torch::manual_seed(4);
  FlexMap model(o);
  model->train();
  const auto ids = time_major_ids(2, 2);
  const auto images = torch::rand({1, 4, 3, 42, 84});
  auto run = [&](bool checkpointing) {
    model->set_activation_checkpointing(checkpointing);
    model->zero_grad();
    torch::manual_seed(9);  // the same dropout masks in both runs
    const auto out = model(images, ids.stream_ids, ids.time_ids);
    torch::manual_seed(10);
    const auto w1 = torch::randn_like(out.logits), w2 = torch::randn_like(out.points);
    ((out.logits * w1).sum() + (out.points * w2).sum()).backward();
    std::vector<torch::Tensor> grads;
    for (const auto& p : model->trainable_parameters()) {
      grads.push_back(p.grad().defined() ? p.grad().clone() : torch::zeros_like(p));
    }
    return std::make_pair(out.points.detach(), grads);
  };
  const auto plain = run(false);
  const auto recomputed = run(true);
  CHECK((plain.first - recomputed.first).abs().max().item<double>() <= 1e-6);
  REQUIRE(plain.second.size() == recomputed.second.size());
  double total = 0;
  for (size_t i = 0; i < plain.second.size(); ++i) {
    INFO("parameter " << i);
    const double scale = std::max(1e-3, plain.second[i].abs().max().item<double>());
    CHECK((plain.second[i] - recomputed.second[i]).abs().max().item<double>() <= 1e-4 * scale);
    total += plain.second[i].abs().sum().item<double>();
  }
  CHECK(total > 0);
  // Checkpointing does nothing without a graph (evaluation).
  torch::NoGradGuard ng;
  model->eval();
  const auto with = model(images, ids.stream_ids, ids.time_ids).points;  // still on
  model->set_activation_checkpointing(false);
  CHECK(torch::equal(with, model(images, ids.stream_ids, ids.time_ids).points));
}
