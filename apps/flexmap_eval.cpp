// flexmap_eval: Evaluate a checkpoint or prediction files: per-view Chamfer AP and scene-level mIoU.
//   flexmap_eval --config C --checkpoint CKPT [--configs front,all6] [--vis N] [--nproc N]  (a) run a model
//     (a) runs on several processes too: --nproc N on this host, or under torchrun / srun; the
//     ranks predict disjoint shares of the samples and rank 0 scores them (docs/distributed.md).
//   flexmap_eval --config C --predictions P --ground-truth G [--configs front,all6] [--vis N]  (b), (c)
// P may hold view-frame predictions, an external method's ego-frame ones (meta.frame "ego") or
// MapTR's nuscmap_results.json (evaluation/maptr_results.h).
// Writes metrics.json, metrics.md, <config>/metrics.json and vis/ into the work dir (docs/evaluation.md).
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <unordered_set>

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/evaluation/drawing.h"
#include "flexmap/evaluation/ego_predictions.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/evaluation/maptr_results.h"
#include "flexmap/evaluation/pictures.h"
#include "flexmap/evaluation/report.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/distributed_setup.h"
#include "flexmap/inference/model_evaluation.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/flexmap.h"
#include "flexmap/training/checkpoint.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
using namespace flexmap::evaluation;

std::string join_numbers(const std::vector<double>& v) {
  std::string s;
  for (double d : v) s += (s.empty() ? "" : ", ") + threshold_key(d);
  return s;
}

// --configs (default eval.camera_configs), each checked against data.camera_configs.
std::vector<std::string> config_names(const AppContext& ctx) {
  const ExperimentOptions& opts = ctx.config->options;
  std::vector<std::string> names = opts.eval().camera_configs();
  if (const auto c = ctx.cli.list("configs")) names = *c;
  if (names.empty()) throw usage_error("--configs: no camera configuration named");
  for (const std::string& n : names) {
    if (opts.data().camera_configs().count(n) == 0) {
      std::vector<std::string> known;
      for (const auto& kv : opts.data().camera_configs()) known.push_back(kv.first);
      throw usage_error("--configs: unknown camera configuration '" + n + "' (defined: " + join(known) + ")");
    }
  }
  return names;
}

// --vis N overrides eval.vis.
void apply_vis(const CommandLine& cli, EvalOptions& eval) {
  if (const auto v = cli.value("vis")) {
    try {
      size_t pos = 0;
      const long long n = std::stoll(*v, &pos);
      if (pos != v->size() || n < 0) throw std::invalid_argument("");
      eval.vis(n);
    } catch (const std::exception&) {
      throw usage_error("--vis: expected a non-negative integer, got '" + *v + "'");
    }
  }
}

// Mode (a): run the model of a checkpoint (folder or model.pt) built from the config.
int run_checkpoint(AppContext& ctx, const std::string& checkpoint) {
  ExperimentOptions opts = ctx.config->options;
  EvalOptions eval = opts.eval();
  apply_vis(ctx.cli, eval);
  opts.eval(eval);
  auto eo = inference::model_eval_options(eval, config_names(ctx));
  eo.settings = {{"config", ctx.cli.config_file() + " (resolved: " + ctx.work_dir + "/config.yaml)"},
                 {"checkpoint", checkpoint}};
  model::FlexMap net(opts.model());
  const std::string device = rank_device(opts.run().device(), ctx.dist);
  net->to(torch::Device(device));
  const std::string file = training::model_file(checkpoint);
  io::LoadSettings lo;
  lo.strict = true;
  io::load_state_dict(*net, file, lo);
  spdlog::info("model weights from {}", file);
  const auto comm = connect_ranks(opts, ctx.dist, device);
  inference::evaluate_model(net, opts.data(), opts.eval(), eo, ctx.work_dir, *comm);
  return 0;
}

int run_eval(AppContext& ctx) {
  const ExperimentOptions& opts = ctx.config->options;
  EvalOptions eval = opts.eval();
  const auto& cli = ctx.cli;
  const auto checkpoint = cli.value("checkpoint");
  const auto pred_path = cli.value("predictions");
  const auto gt_path = cli.value("ground-truth");
  if (checkpoint && (pred_path || gt_path)) {
    throw usage_error("--checkpoint and --predictions/--ground-truth are exclusive (see flexmap_eval --help)");
  }
  if (checkpoint) return run_checkpoint(ctx, *checkpoint);
  if (ctx.dist.distributed()) {
    throw usage_error(
        "a multi-process launch (--nproc, torchrun, srun) applies to --checkpoint only; "
        "--predictions / --ground-truth run in one process");
  }
  if (!pred_path || !gt_path) {
    throw usage_error(
        "give --predictions FILE and --ground-truth FILE (or --checkpoint FILE) (see flexmap_eval --help)");
  }
  apply_vis(cli, eval);
  const std::vector<std::string> names = config_names(ctx);
  std::vector<NamedConfig> configs;
  std::set<std::string> streams;
  for (const std::string& n : names) {
    const auto it = opts.data().camera_configs().find(n);
    configs.emplace_back(n, it->second);
    streams.insert(it->second.begin(), it->second.end());
  }

  ReadSettings read;
  read.num_threads = static_cast<int>(eval.num_threads());
  const ResultFile gt = read_result_file(*gt_path, FileKind::kGroundTruth, read);
  const PredictionFormat format = prediction_format(*pred_path);
  const bool maptr = format == PredictionFormat::kMapTR;
  const bool ego = maptr || read_result_meta(*pred_path, FileKind::kPredictions).frame == CoordinateFrame::kEgo;
  // View-frame predictions are streamed through the matching (only what mIoU and the pictures
  // draw is kept); ego-frame ones (MapTR's file included) are read whole, moved to the view frames
  // and written out.
  ResultFile pred;
  EvalResult result;
  if (ego) {
    spdlog::info("{}: {} of ego-frame predictions; moving them to the view frames with the GT pipeline", *pred_path,
                 format_name(format));
    pred = ego_predictions_to_views(maptr ? read_maptr_results(*pred_path, eval.classes())
                                          : read_result_file(*pred_path, FileKind::kPredictions, read),
                                    gt, streams, opts.data().gt(), eval.num_threads());
    write_result_file(ctx.work_dir + "/predictions_view.json", pred, FileKind::kPredictions, read.num_threads);
    result = evaluate(gt, pred, configs, eval, opts.data().gt().bev_range());
  } else {
    std::unordered_set<std::string> drawn;  // the prediction frames the pictures need
    for (const NamedConfig& c : configs) {
      if (eval.vis() > 0) drawn.merge(picture_frames(gt, c, eval.vis()));
    }
    result = evaluate_file(gt, *pred_path, configs, eval, opts.data().gt().bev_range(), read,
                           eval.vis() > 0 ? &pred : nullptr, &drawn);
  }

  ReportSettings settings = {
      {"config", cli.config_file() + " (resolved: " + ctx.work_dir + "/config.yaml)"},
      {"mode", maptr ? "MapTR's nuscmap_results.json (LiDAR axes) moved to the view frames (paper baseline protocol)"
               : ego ? "ego-frame predictions moved to the view frames (paper baseline protocol)"
                     : "view-frame predictions"},
      {"predictions", *pred_path},
      {"ground_truth", *gt_path},
      {"classes", join(eval.classes())},
      {"thresholds", join_numbers(eval.thresholds()) + " m (Chamfer)"},
      {"num_points", std::to_string(eval.num_points())},
      {"bev_range", join_numbers(opts.data().gt().bev_range()) + " m (view frame)"},
      {"AP", "area under the monotone precision envelope (MapTR / mmdet 'area'), per stream, averaged over streams"},
      {"miou", eval.miou() + ", canvas " + std::to_string(eval.canvas()[0]) + " x " + std::to_string(eval.canvas()[1]) +
                   ", ego range " + join_numbers(eval.miou_range()) + " m, line width " +
                   threshold_key(eval.line_width()) + " m, score >= " + threshold_key(eval.score_threshold())},
      {"configs", join(names)}};
  std::fputs(format_report(result, settings).c_str(), stdout);
  std::fflush(stdout);
  write_reports(ctx.work_dir, result, settings);
  spdlog::info("metrics written to {}/metrics.json and metrics.md", ctx.work_dir);

  if (eval.vis() > 0) {
    DrawSettings ds;
    ds.classes = eval.classes();
    ds.bev_range = opts.data().gt().bev_range();
    ds.score_threshold = eval.score_threshold();
    const std::string gt_dir = std::filesystem::path(*gt_path).parent_path().string();
    for (const NamedConfig& c : configs) write_config_pictures(ctx.work_dir, gt, pred, c, eval.vis(), ds, gt_dir);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_eval",
                        "Evaluate a checkpoint or prediction files: per-view Chamfer AP and scene-level mIoU.",
                        /*uses_config=*/true,
                        {}};
  spec.options = {
      {"checkpoint", "PATH", "checkpoint folder or model.pt to run on the validation split (mode a)", false},
      {"predictions", "FILE",
       "predictions JSON to score: docs/design.md 4.1 (view or ego frame) or MapTR's nuscmap_results.json", false},
      {"ground-truth", "FILE", "ground-truth JSON to score against", false},
      {"configs", "LIST", "camera configurations to evaluate, comma separated (default eval.camera_configs)", false},
      {"vis", "N", "write pictures for the first N samples of each configuration", false},
      {"nproc", "N", "with --checkpoint: N processes on this host share the samples (docs/distributed.md)", false}};
  if (const auto code = flexmap::experiment::launch_if_requested(spec.name, argc, argv)) return *code;
  return flexmap::experiment::run_app(spec, argc, argv, run_eval);
}
