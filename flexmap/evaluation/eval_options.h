#pragma once
// Options of evaluation (YAML node `eval`): the Chamfer-AP and mIoU protocol (docs/design.md section 4).
#include <cstdint>
#include <string>
#include <vector>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::evaluation {

struct EvalOptions {
  TORCH_ARG(std::vector<std::string>, classes) = {"divider", "ped_crossing", "boundary"};
  TORCH_ARG(std::vector<double>, thresholds) = {0.5, 1.0, 1.5};  // Chamfer thresholds, m
  TORCH_ARG(int64_t, num_points) = 100;                          // resampling of predictions and GT
  TORCH_ARG(int64_t, top_k) = 50;                                // predictions kept per view
  // Model evaluation (--checkpoint, end of training): T of the temporal context (the latest frame
  // plus T-1 preceding ones), every sample_stride-th validation sample (indices 0, k, 2k, ...:
  // with k > 1 the scored samples spread over more scenes), and at most N of them (0 = all).
  TORCH_ARG(int64_t, num_frames) = 1;
  TORCH_ARG(int64_t, sample_stride) = 1;
  TORCH_ARG(int64_t, num_samples) = 0;
  TORCH_ARG(std::vector<std::string>, camera_configs) = {"front", "back", "front_back", "all6"};
  TORCH_ARG(std::vector<int64_t>, canvas) = {200, 400};  // mIoU raster [H, W]
  TORCH_ARG(double, line_width) = 2.0;                   // mIoU line width, m
  TORCH_ARG(int64_t, num_threads) = 0;                   // 0 = all cores
  TORCH_ARG(int64_t, vis) = 0;                           // pictures for the first N samples
  // mIoU: "auto" (when the ground truth carries camera metadata), "on" (required), "off".
  TORCH_ARG(std::string, miou) = "auto";
  // Ego-frame area of the mIoU canvas, [x_min, y_min, x_max, y_max] m: x (forward) spans the
  // canvas width, y (left) its height (0.3 m/px with the default canvas).
  TORCH_ARG(std::vector<double>, miou_range) = {-60.0, -30.0, 60.0, 30.0};
  // Predictions with score >= this are rasterised for mIoU and drawn in pictures (AP uses all).
  TORCH_ARG(double, score_threshold) = 0.4;
  // Model evaluation on CUDA: the geometry transformer under bf16 autocast (train.bf16's
  // counterpart; an error on the CPU, which runs float32).
  TORCH_ARG(bool, bf16) = false;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, classes, thresholds, num_points, top_k, num_frames, sample_stride, num_samples, camera_configs,
                   canvas, line_width, num_threads, vis, miou, miou_range, score_threshold, bf16)
    v.check(num_frames() >= 1, "num_frames", "must be >= 1");
    v.check(sample_stride() >= 1, "sample_stride", "must be >= 1");
    v.check(num_samples() >= 0, "num_samples", "must be >= 0 (0 = all)");
    v.check(!classes().empty(), "classes", "must name at least one class");
    v.check(!thresholds().empty(), "thresholds", "must list at least one threshold");
    for (const double t : thresholds()) v.check(t > 0, "thresholds", "every threshold must be > 0");
    v.check(num_points() >= 2, "num_points", "must be >= 2");
    v.check(top_k() >= 1, "top_k", "must be >= 1");
    v.check(canvas().size() == 2 && canvas()[0] > 0 && canvas()[1] > 0, "canvas", "must be [H, W] > 0");
    v.check(line_width() > 0, "line_width", "must be > 0");
    v.check(num_threads() >= 0, "num_threads", "must be >= 0");
    v.check(vis() >= 0, "vis", "must be >= 0");
    v.check(thresholds().size() <= 32, "thresholds", "at most 32 thresholds");
    check_choice(v, "miou", miou(), {"auto", "on", "off"});
    v.check(miou_range().size() == 4 && miou_range()[0] < miou_range()[2] && miou_range()[1] < miou_range()[3],
            "miou_range", "must be [x_min, y_min, x_max, y_max] with x_min < x_max, y_min < y_max");
    v.check(score_threshold() >= 0 && score_threshold() <= 1, "score_threshold", "must be in [0, 1]");
  }
};

}  // namespace flexmap::evaluation
