#pragma once
// The root of the configuration tree: one section per area. Each section's struct lives with its
// area (header-only option structs); this file only assembles them.
#include <cstdint>
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

#include "flexmap/data/data_options.h"
#include "flexmap/deploy/export_options.h"
#include "flexmap/distributed/dist_options.h"
#include "flexmap/evaluation/eval_options.h"
#include "flexmap/model/model_options.h"
#include "flexmap/training/train_options.h"

namespace flexmap::experiment {

// "cpu", "cuda" or "cuda:N" (N a device index).
inline bool is_device_name(const std::string& d) {
  if (d == "cpu" || d == "cuda") return true;
  if (d.rfind("cuda:", 0) != 0 || d.size() == 5) return false;
  for (size_t i = 5; i < d.size(); ++i)
    if (d[i] < '0' || d[i] > '9') return false;
  return true;
}

struct RunOptions {
  TORCH_ARG(std::string, name) = "";
  TORCH_ARG(int64_t, seed) = 0;
  TORCH_ARG(std::string, work_dir) = "";   // "" = work_dirs/<name>; --work-dir overrides
  TORCH_ARG(int64_t, num_threads) = 0;     // intra-op threads; 0 = all cores
  TORCH_ARG(std::string, device) = "cpu";  // cpu | cuda | cuda:N
  TORCH_ARG(std::string, log_level) = "info";

 public:
  template <class V> void visit(V& v) {
    v.required("name", name());
    FLEXMAP_FIELDS(v, seed, work_dir, num_threads, device, log_level)
    v.check(!name().empty(), "name", "must not be empty");
    v.check(num_threads() >= 0, "num_threads", "must be >= 0");
    v.check(is_device_name(device()), "device", "must be one of cpu, cuda, cuda:N (got '" + device() + "')");
    check_choice(v, "log_level", log_level(), {"trace", "debug", "info", "warn", "error"});
  }
};

struct ExperimentOptions {
  TORCH_ARG(RunOptions, run) = {};
  TORCH_ARG(model::ModelOptions, model) = {};
  TORCH_ARG(data::DataOptions, data) = {};
  TORCH_ARG(training::TrainOptions, train) = {};
  TORCH_ARG(evaluation::EvalOptions, eval) = {};
  TORCH_ARG(deploy::ExportOptions, export_options) = {};
  TORCH_ARG(dist::DistOptions, dist) = {};

 public:
  template <class V> void visit(V& v) {
    v.required("run", run());
    FLEXMAP_FIELDS(v, model, data, train, eval, dist)
    v("export", export_options());
    for (const auto& name : train().camera_configs()) {
      v.check(data().camera_configs().count(name) > 0, "train.camera_configs",
              "'" + name + "' is not defined under data.camera_configs");
    }
    for (const auto& name : eval().camera_configs()) {
      v.check(data().camera_configs().count(name) > 0, "eval.camera_configs",
              "'" + name + "' is not defined under data.camera_configs");
    }
    // P, the points per element, is both the GT's resampling and the decoder's point queries.
    v.check(data().gt().num_points() == model().decoder().num_points(), "data.gt.num_points",
            "is " + std::to_string(data().gt().num_points()) + " but model.decoder.num_points is " +
                std::to_string(model().decoder().num_points()) + ": both are P and must be equal");
    v.check(train().loss().pv_seg_weight() == 0 || model().aux_seg().pv_seg(), "train.loss.pv_seg_weight",
            "needs the head: set model.aux_seg.pv_seg: true");
    v.check(data().camera_configs().count(export_options().camera_config()) > 0, "export.camera_config",
            "'" + export_options().camera_config() + "' is not defined under data.camera_configs");
  }
};

// The sections training reads.
inline training::TrainerOptions trainer_options(const ExperimentOptions& o) {
  training::TrainerOptions t;
  t.seed = o.run().seed();
  t.device = o.run().device();
  t.model = o.model();
  t.data = o.data();
  t.train = o.train();
  return t;
}

}  // namespace flexmap::experiment
