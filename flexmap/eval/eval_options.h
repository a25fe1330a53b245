#pragma once
// Options of evaluation (YAML node `eval`): the Chamfer-AP and mIoU protocol (DESIGN.md section 4).
#include <cstdint>
#include <string>
#include <vector>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::eval {

struct EvalOptions {
  TORCH_ARG(std::vector<std::string>, classes) = {"divider", "ped_crossing", "boundary"};
  TORCH_ARG(std::vector<double>, thresholds) = {0.5, 1.0, 1.5};  // Chamfer thresholds, m
  TORCH_ARG(int64_t, num_points) = 100;        // resampling of predictions and GT
  TORCH_ARG(int64_t, top_k) = 50;              // predictions kept per view
  TORCH_ARG(std::vector<std::string>, camera_configs) = {"front", "back", "front_back", "all6"};
  TORCH_ARG(std::vector<int64_t>, canvas) = {200, 400};  // mIoU raster [H, W]
  TORCH_ARG(double, line_width) = 2.0;         // mIoU line width, m
  TORCH_ARG(int64_t, num_threads) = 0;         // 0 = all cores
  TORCH_ARG(int64_t, vis) = 0;                 // pictures for the first N samples

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, classes, thresholds, num_points, top_k, camera_configs, canvas, line_width,
                   num_threads, vis)
    v.check(!classes().empty(), "classes", "must name at least one class");
    v.check(!thresholds().empty(), "thresholds", "must list at least one threshold");
    for (const double t : thresholds()) v.check(t > 0, "thresholds", "every threshold must be > 0");
    v.check(num_points() >= 2, "num_points", "must be >= 2");
    v.check(top_k() >= 1, "top_k", "must be >= 1");
    v.check(canvas().size() == 2 && canvas()[0] > 0 && canvas()[1] > 0, "canvas", "must be [H, W] > 0");
    v.check(line_width() > 0, "line_width", "must be > 0");
    v.check(num_threads() >= 0, "num_threads", "must be >= 0");
    v.check(vis() >= 0, "vis", "must be >= 0");
  }
};

}  // namespace flexmap::eval
