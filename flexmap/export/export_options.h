#pragma once
// Options of model export (YAML node `export`).
#include <cstdint>
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::export_ {

struct ExportOptions {
  TORCH_ARG(std::string, output) = "model.torchscript.pt";  // relative to the work dir
  TORCH_ARG(std::string, camera_config) = "all6";           // rig traced for the example input
  TORCH_ARG(int64_t, num_frames) = 1;                       // T of the example input

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, output, camera_config, num_frames)
    v.check(!output().empty(), "output", "must not be empty");
    v.check(num_frames() >= 1, "num_frames", "must be >= 1");
  }
};

}  // namespace flexmap::export_
