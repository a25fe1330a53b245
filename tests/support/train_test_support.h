#pragma once
// A whole experiment at test size: the smoke config with a very small model, a small synthetic
// world and 4 frames per step, so a training step takes a fraction of a second.
#include "flexmap/experiment/experiment_config.h"

namespace flexmap::testing {

inline experiment::ExperimentOptions small_experiment(int64_t max_iters = 4) {
  auto o = experiment::load_experiment_config("configs/smoke.yaml").options;
  auto& m = o.model();
  m.geometry().embed_dim(32).depth(2).num_heads(2).num_register_tokens(2).out_layers({0, 1, 1, 1});
  m.geometry().patch_embed().depth(1).num_heads(2);
  m.fusion().features(16).out_channels({8, 16, 16, 16});
  m.enhancer().num_layers(1).num_heads(2).ffn_dims(32);
  m.decoder().num_layers(2).num_instances(6).num_heads(2).num_sampling_points(2).ffn_dims(32).dropout(0.1);
  o.data().image_size({56, 98});
  o.data().synthetic().num_train_samples(40).num_val_samples(4).frames_per_scene(5);
  o.train().max_iters(max_iters).frames_per_batch(4).num_frames({1, 2});
  o.train().camera_configs({"front", "front_back"}).camera_config_weights({});
  o.train().checkpoint_interval(2).log_interval(1).num_workers(1);
  o.train().optimizer().warmup_iters(2);
  o.eval().num_samples(2).top_k(5).camera_configs({"front"});
  return o;
}

}  // namespace flexmap::testing
