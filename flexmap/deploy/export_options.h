#pragma once
// Options of model export (YAML node `export`).
#include <cstdint>
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::deploy {

struct ExportOptions {
  TORCH_ARG(std::string, output) = "model.torchscript.pt";  // relative to the work dir
  TORCH_ARG(std::string, camera_config) = "all6";           // rig traced for the example input
  TORCH_ARG(int64_t, num_frames) = 1;                       // T of the example input
  // The geometry transformer's weights in bfloat16 (train.bf16's counterpart: TorchScript keeps no
  // autocast, so the export casts instead); its tokens go on in float32. For CUDA deployment.
  TORCH_ARG(bool, bf16) = false;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, output, camera_config, num_frames, bf16)
    v.check(!output().empty(), "output", "must not be empty");
    v.check(num_frames() >= 1, "num_frames", "must be >= 1");
  }
};

}  // namespace flexmap::deploy
