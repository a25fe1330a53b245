#include "flexmap/inference/model_evaluation.h"

#include <cstdio>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/evaluation/frame_codec.h"
#include "flexmap/evaluation/pictures.h"
#include "flexmap/inference/predict.h"

namespace flexmap::inference {

ModelEvalSettings model_eval_options(const evaluation::EvalOptions& eval, std::vector<std::string> configs) {
  ModelEvalSettings eo;
  eo.configs = std::move(configs);
  eo.num_frames = eval.num_frames();
  eo.sample_stride = eval.sample_stride();
  eo.num_samples = eval.num_samples();
  return eo;
}

namespace {

// Rank 0 gets every rank's frames of `file` appended to its own, in rank order (the shards are
// contiguous, so that is sample order); the other ranks' files are emptied. The frames travel as
// exact bytes (evaluation/frame_codec.h).
void gather_frames(evaluation::ResultFile& file, dist::Communicator& comm, const std::string& what) {
  if (comm.world_size() == 1) return;  // one rank: every frame is here
  const auto parts = comm.gather_bytes(evaluation::encode_frames(file.frames), 0, what);
  file.frames.clear();
  for (size_t r = 0; r < parts.size(); ++r) {
    for (auto& f : evaluation::decode_frames(parts[r], "rank " + std::to_string(r) + "'s " + what)) {
      file.frames.push_back(std::move(f));
    }
  }
}

}  // namespace

evaluation::EvalResult evaluate_model(model::FlexMap& model, const data::DataOptions& data_options,
                                      const evaluation::EvalOptions& eval_options, const ModelEvalSettings& eo,
                                      const std::string& dir, dist::Communicator& comm) {
  if (eval_options.bf16() && !model->parameters().front().is_cuda())
    throw config_error("", "eval.bf16", "bf16 autocast needs a CUDA device (the model is on the CPU)");
  // eval.bf16: the geometry transformer in bf16, the rest float32, for this evaluation only (the
  // training's settings come back after it, also on an error).
  struct RestoreBf16 {
    model::FlexMap& m;
    bool geometry, trainable;
    ~RestoreBf16() { m->set_bf16(geometry, trainable); }
  } restore{model, model->bf16_geometry(), model->bf16_trainable()};
  model->set_bf16(eval_options.bf16(), false);
  const auto dataset_ptr = data::make_dataset(data_options, data::Split::kVal);
  const data::Dataset& dataset = *dataset_ptr;
  PredictSettings po;
  po.top_k = eval_options.top_k();
  po.num_frames = eo.num_frames;
  po.sample_stride = eo.sample_stride;
  po.num_samples = eo.num_samples;
  po.classes = eval_options.classes();
  po.shard_rank = comm.rank();
  po.shard_count = comm.world_size();
  const bool main_process = comm.rank() == 0;
  const auto indices = predicted_indices(dataset.size(), po);
  const std::string which = po.sample_stride > 1 ? " (one in " + std::to_string(po.sample_stride) + " of " +
                                                       std::to_string(dataset.size()) + ")"
                                                 : "";
  evaluation::EvalResult merged;
  evaluation::DrawSettings ds;
  ds.classes = eval_options.classes();
  ds.bev_range = data_options.gt().bev_range();
  ds.score_threshold = eval_options.score_threshold();
  for (const auto& name : eo.configs) {
    const auto it = data_options.camera_configs().find(name);
    if (it == data_options.camera_configs().end()) {
      throw usage_error("unknown camera configuration '" + name + "' (see data.camera_configs)");
    }
    const evaluation::NamedConfig config(name, it->second);
    spdlog::info("evaluating {} ({} cameras) on {} validation samples{}", name, it->second.size(), indices.size(),
                 which);
    auto set = predict_dataset(model, dataset, config.second, po);
    gather_frames(set.predictions, comm, name + " predictions");
    gather_frames(set.ground_truth, comm, name + " ground truth");
    if (!main_process) continue;
    const std::string sub = (std::filesystem::path(dir) / name).string();
    evaluation::write_result_file(sub + "/predictions.json", set.predictions, evaluation::FileKind::kPredictions);
    evaluation::write_result_file(sub + "/ground_truth.json", set.ground_truth, evaluation::FileKind::kGroundTruth);
    auto result =
        evaluation::evaluate(set.ground_truth, set.predictions, {config}, eval_options, data_options.gt().bev_range());
    merged.classes = result.classes;
    merged.thresholds = result.thresholds;
    for (auto& c : result.configs) merged.configs.push_back(std::move(c));
    for (auto& w : result.warnings) merged.warnings.push_back(std::move(w));
    // Drawn now, so that one configuration's predictions are held at a time (docs/reliability.md:
    // memory of an evaluation).
    if (eval_options.vis() > 0) {
      evaluation::write_config_pictures(dir, set.ground_truth, set.predictions, config, eval_options.vis(), ds, dir);
    }
  }
  if (!main_process) {
    comm.barrier("the barrier after the evaluation in " + dir);
    return merged;
  }
  auto settings = eo.settings;
  settings.emplace_back("mode", "model predictions, top " + std::to_string(po.top_k) +
                                    " per view by sigmoid score (no threshold), T = " + std::to_string(eo.num_frames));
  settings.emplace_back("validation samples", std::to_string(indices.size()) + which);
  settings.emplace_back("predictions", dir + "/<config>/predictions.json");
  std::fputs(evaluation::format_report(merged, settings).c_str(), stdout);
  std::fflush(stdout);
  evaluation::write_reports(dir, merged, settings);
  spdlog::info("metrics written to {}/metrics.json and metrics.md", dir);
  comm.barrier("the barrier after the evaluation in " + dir);
  return merged;
}

}  // namespace flexmap::inference
