// flexmap_train: Train FlexMap (multi-config dynamic batching, checkpoints, --resume), then
// evaluate the final model on the validation split (eval.camera_configs) and plot the loss curve.
//   flexmap_train --config configs/smoke.yaml [--resume | --load-from FILE] [--max-iters N] [--no-eval]
//                 [--nproc N]
// Multi-process (docs/distributed.md): under torchrun / srun every process is one rank; --nproc N
// starts N ranks on this host itself.
#include <cstdio>
#include <filesystem>
#include <optional>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/stop_signal.h"
#include "flexmap/core/work_dir_lock.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/distributed_setup.h"
#include "flexmap/inference/model_evaluation.h"
#include "flexmap/training/loss_curve.h"
#include "flexmap/training/train_hooks.h"
#include "flexmap/training/trainer.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;

int run_train(AppContext& ctx) {
  const ExperimentOptions& opts = ctx.config->options;
  const auto& cli = ctx.cli;
  if (cli.flag("resume") && cli.value("load-from")) throw usage_error("--resume and --load-from are exclusive");
  std::string metrics;  // the last evaluation's folder (set by the evaluation hook)
  // Rank 0 holds the work dir's lock for the whole run.
  std::optional<WorkDirLock> lock;
  if (ctx.dist.rank == 0) lock.emplace(ctx.work_dir, "flexmap_train");
  install_stop_handlers();
  auto to = trainer_options(opts);
  to.device = rank_device(to.device, ctx.dist);
  const auto comm = connect_ranks(opts, ctx.dist, to.device);
  training::Trainer trainer(to, ctx.work_dir, resolved_config_yaml(opts), comm);
  if (cli.flag("resume") && !trainer.resume()) {
    throw usage_error("--resume: no checkpoint in " + trainer.checkpoints_dir());
  }
  if (const auto path = cli.value("load-from")) trainer.load_from(*path);
  const int64_t until = cli.positive("max-iters").value_or(0);
  const bool evaluate = !cli.flag("no-eval");
  if (evaluate)
    trainer.register_hook(std::make_shared<training::EvalHook>([&](int64_t step, const std::string& folder) {
      auto eo = inference::model_eval_options(opts.eval(), opts.eval().camera_configs());
      eo.settings = {{"config", cli.config_file() + " (resolved: " + ctx.work_dir + "/config.yaml)"},
                     {"checkpoint", folder},
                     {"step", std::to_string(step)}};
      const std::string dir = ctx.work_dir + "/eval/iter_" + std::to_string(step);
      inference::evaluate_model(trainer.model(), opts.data(), opts.eval(), eo, dir, *comm);
      metrics = dir;
    }));
  const auto folder = trainer.run(until);
  if (!trainer.is_main_process()) return trainer.stopped_by() ? 128 + trainer.stopped_by() : 0;
  const std::string log = ctx.work_dir + "/train_log.jsonl";
  const std::string curve = ctx.work_dir + "/loss_curve.png";
  if (std::filesystem::exists(log)) {
    training::write_loss_curve(curve, training::read_loss_log(log, training::is_headline_term),
                               "FlexMap training loss (" + opts.run().name() + ")");
  }
  if (const int signal = trainer.stopped_by()) {
    std::printf("\nflexmap_train stopped by %s at step %lld\n  checkpoint: %s\n  continue with --resume\n",
                stop_signal_name(signal), static_cast<long long>(trainer.step()), folder.c_str());
    std::fflush(stdout);
    return 128 + signal;  // the shell's convention for a run ended by a signal
  }
  std::printf("\nflexmap_train finished at step %lld\n  checkpoint: %s\n  log:        %s\n  loss curve: %s\n",
              static_cast<long long>(trainer.step()), folder.c_str(), log.c_str(), curve.c_str());
  if (!metrics.empty()) {
    std::printf("  report:     %s/metrics.md\n  metrics:    %s/metrics.json\n  pictures:   %s/vis/\n", metrics.c_str(),
                metrics.c_str(), metrics.c_str());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_train",
                        "Train FlexMap (multi-config dynamic batching, checkpoints, --resume), then evaluate it.",
                        /*uses_config=*/true,
                        {}};
  spec.options = {
      {"resume", "", "continue from the latest checkpoint in the work dir", false},
      {"load-from", "FILE", "initialise the weights from a checkpoint folder or model file (weights only)", false},
      {"max-iters", "N", "stop after step N (a shorter run of the same schedule)", false},
      {"no-eval", "", "skip the evaluation hook (periodic and final)", false},
      {"nproc", "N", "start N processes on this host, one rank each (docs/distributed.md)", false}};
  // --nproc: this process only launches the ranks (each then runs the lines below).
  if (const auto code = flexmap::experiment::launch_if_requested(spec.name, argc, argv)) return *code;
  return flexmap::experiment::run_app(spec, argc, argv, run_train);
}
