#pragma once
// Evaluation of a model (the evaluation issue's mode (a), also run at the end of training): for
// each named camera configuration, the model runs on the validation split with only that
// configuration's cameras (predict.h); <dir>/<config>/predictions.json and ground_truth.json are
// written (docs/design.md 4.1), scored with the evaluator, and the merged report goes to
// <dir>/metrics.json and metrics.md (plus pictures under <dir>/vis/ when eval.vis > 0).
//
// Multi-process (`comm`): every rank predicts its contiguous share of the scored samples; the
// frames are gathered to rank 0 in sample order (as exact bytes: evaluation/frame_codec.h), and rank 0
// alone writes the files, scores and reports, so the metrics are
// exactly those of one process. A barrier ends each evaluation; the other ranks return an empty
// result.
#include <string>
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/distributed/communicator.h"
#include "flexmap/evaluation/eval_options.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/evaluation/report.h"
#include "flexmap/model/flexmap.h"

namespace flexmap::inference {

struct ModelEvalSettings {
  std::vector<std::string> configs;     // camera configuration names (data.camera_configs)
  int64_t num_frames = 1;               // T of the temporal context
  int64_t sample_stride = 1;            // validation samples 0, k, 2k, ...
  int64_t num_samples = 0;              // at most N of them; 0 = all
  evaluation::ReportSettings settings;  // extra lines above the table (checkpoint, step, ...)
};

// configs, num_frames, sample_stride and num_samples from the `eval` options.
ModelEvalSettings model_eval_options(const evaluation::EvalOptions& eval, std::vector<std::string> configs);

// The validation split of `data` (data::make_dataset), scored with `eval`. Each rank of `comm`
// predicts its shard of the samples; rank 0 gathers them, scores and writes the reports into `dir`.
evaluation::EvalResult evaluate_model(model::FlexMap& model, const data::DataOptions& data_options,
                                      const evaluation::EvalOptions& eval_options, const ModelEvalSettings& eo,
                                      const std::string& dir, dist::Communicator& comm);

}  // namespace flexmap::inference
