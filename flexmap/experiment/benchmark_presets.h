#pragma once
// The presets the benchmarks time (apps/flexmap_bench, bench/), read from the shipped configs so
// that the benchmarks follow them:
//   tiny:  configs/_base_/model/flexmap_tiny.yaml at data.image_size of
//          configs/_base_/data/synthetic.yaml (112 x 196)
//   paper: configs/_base_/model/flexmap_paper.yaml (VGGT-1B) at data.image_size of
//          configs/_base_/data/nuscenes.yaml (the paper's 294 x 518)
//   smoke: an image size only, configs/smoke.yaml's
// The models have random weights (model.geometry.random_weights): timing does not depend on them.
// Paths are relative to the repository root, where the benchmarks run.
#include <cstdint>
#include <string>
#include <vector>

#include "flexmap/experiment/experiment_options.h"

namespace flexmap::experiment {

struct BenchmarkPreset {
  std::string model_config;         // the model fragment
  ExperimentOptions options;        // loaded from it, with random weights
  std::vector<int64_t> image_size;  // [H, W]
};

// "tiny" or "paper"; anything else is a usage error naming them.
BenchmarkPreset benchmark_preset(const std::string& name);
// [H, W] of "tiny", "paper" or "smoke"; anything else is a usage error naming them.
std::vector<int64_t> preset_image_size(const std::string& name);

}  // namespace flexmap::experiment
