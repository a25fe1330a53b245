#pragma once
// The golden VGGT fixture ($FLEXMAP_VGGT_FIXTURE, else vggt_tiny/ of the test fixtures) and a tiny
// random configuration for tests that need no fixture.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "flexmap/io/state_dict.h"
#include "flexmap/model/model_options.h"
#include "flexmap/model/vggt/aggregator_options.h"
#include "support/catch.h"
#include "support/fixtures.h"

namespace flexmap::testing {

// The fixture folder; throws when it is missing.
inline std::string vggt_fixture_dir() {
  if (const char* env = std::getenv("FLEXMAP_VGGT_FIXTURE")) return existing_dir(env, "$FLEXMAP_VGGT_FIXTURE");
  return existing_dir(fixture_dir() + "/vggt_tiny", "VGGT fixture");
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// AggregatorOptions from the fixture's config.json, returning every step.
inline model::vggt::AggregatorOptions options_from_fixture_config(const nlohmann::json& cfg) {
  model::vggt::AggregatorOptions o;
  o.img_size(cfg.at("img_size").get<int64_t>());
  o.embed_dim(cfg.at("embed_dim").get<int64_t>());
  o.depth(cfg.at("depth").get<int64_t>());
  o.num_heads(cfg.at("num_heads").get<int64_t>());
  o.num_register_tokens(cfg.at("num_register_tokens").get<int64_t>());
  o.mlp_ratio(cfg.value("mlp_ratio", 4.0));
  o.patch_embed().depth(cfg.at("dino").at("depth").get<int64_t>());
  o.patch_embed().num_heads(cfg.at("dino").at("num_heads").get<int64_t>());
  o.patch_embed().mlp_ratio(cfg.at("dino").value("mlp_ratio", 4.0));
  std::vector<int64_t> all;
  for (int64_t i = 0; i < o.depth(); ++i) all.push_back(i);
  o.out_layers(all);
  return o;
}

// FusionOptions from the fixture's `dpt` entry (its `layers` are the aggregator steps fused).
inline model::FusionOptions fusion_options_from_fixture_config(const nlohmann::json& cfg) {
  const auto& dpt = cfg.at("dpt");
  model::FusionOptions o;
  o.features(dpt.at("features").get<int64_t>());
  o.out_channels(dpt.at("out_channels").get<std::vector<int64_t>>());
  o.down_ratio(dpt.at("down_ratio").get<int64_t>());
  return o;
}

// The tensor stored under `key` (fails the test when absent).
inline torch::Tensor find_tensor(const io::NamedTensors& tensors, const std::string& key) {
  for (const auto& [k, t] : tensors) {
    if (k == key) return t;
  }
  FAIL("key " << key << " not in fixture");
  return {};
}

// A small random aggregator configuration (CPU-fast).
inline model::vggt::AggregatorOptions tiny_options() {
  model::vggt::AggregatorOptions o;
  o.img_size(56).embed_dim(32).depth(3).num_heads(2).num_register_tokens(2).mlp_ratio(2.0);
  o.patch_embed().depth(1).num_heads(2).mlp_ratio(2.0);
  o.out_layers({0, 2});
  return o;
}

}  // namespace flexmap::testing
