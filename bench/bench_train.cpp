// Benchmark of training steps of a preset on the CPU (not a unit test):
//   bench_train [--config configs/smoke.yaml] [--sizes 2,6,12,24] [--frames-per-batch 24]
//               [--steps 3] [--threads 0 (= every hardware thread)] [--set KEY=VALUE ...] [--json]
// For each S = V x T (S=2: front_back T=1, 6: all6 T=1, 12: all6 T=2, 24: all6 T=4; others:
// front with T=S), B = floor(frames_per_batch / S) sequences per step, as dynamic batching
// builds them. Prints the data time, the step time (forward + loss + backward + AdamW), frames/s
// and the peak resident memory of the steps of that S (the kernel's high-water mark is reset
// before each S through /proc/self/clear_refs), then the step's phases: the forward's stages
// (FlexMapImpl::forward_timed), the loss (targets matched per view and layer), the backward
// pass and gradient clipping + AdamW. The step is the trainer's own (Trainer::run_step: device
// copies, the finiteness checks, the agreement of the step), so its time includes what the trainer
// does around the model, and a config the trainer rejects fails here; it runs at the optimiser's
// first learning rate (the schedule is a hook of Trainer::run, and time does not depend on it).
// On CUDA (--set run.device=cuda) the peak is also the CUDA allocator's (reset before each S), and
// the trainer synchronises the device at the end of each step. --json adds one JSON line per S.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/data/data_options.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/env_info.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/model/flexmap.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/trainer.h"
#include "flexmap/training/training_loss.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int run(AppContext& ctx) {
  const auto& cli = ctx.cli;
  const std::string config = cli.value("config").value_or("configs/smoke.yaml");
  const auto sizes = cli.positive_list("sizes").value_or(std::vector<int64_t>{2, 6, 12, 24});
  const int64_t fpb = cli.positive("frames-per-batch").value_or(24);
  const auto steps = static_cast<int>(cli.positive("steps").value_or(3));
  const bool json = cli.flag("json");
  auto threads = static_cast<int>(cli.non_negative("threads").value_or(0));
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(threads);

  const auto overrides = cli.values("set");
  const auto options = load_experiment_config(config, overrides).options;
  training::Trainer trainer(trainer_options(options), "", "");  // the trainer's own step, timed
  const auto& scenes = trainer.dataset().scenes();
  const auto lo = training::loader_options(trainer.options(), *trainer.model());
  std::printf("bench_train: %s, image %lldx%lld, %lld frames per step, %d threads, %d steps per size\n", config.c_str(),
              static_cast<long long>(options.data().image_size()[0]),
              static_cast<long long>(options.data().image_size()[1]), static_cast<long long>(fpb), threads, steps);
  std::printf("%4s %4s %4s %10s %10s %10s %10s\n", "S", "B", "T", "data s", "step s", "frames/s", "peak GiB");
  for (const int64_t s : sizes) {
    data::BatchPlan plan;
    const auto& configs = options.data().camera_configs();
    if (s == 2) {
      plan.cameras = configs.at("front_back"), plan.num_frames = 1;
    } else if (s % 6 == 0) {
      plan.cameras = configs.at("all6"), plan.num_frames = s / 6;
    } else {
      plan.cameras = configs.at("front"), plan.num_frames = s;
    }
    const int64_t b = std::max<int64_t>(1, fpb / s);
    reset_peak_resident();
    flexmap::experiment::reset_cuda_peak(trainer.options().device);
    double data_s = 0, step_s = 0, loss_s = 0, backward_s = 0, optimizer_s = 0;
    model::StageTimes stages;
    for (int i = 0; i <= steps; ++i) {  // i = 0 warms up
      plan.samples.clear();
      for (int64_t k = 0; k < b; ++k) {  // the latest frames of scenes
        const int64_t scene = (k + 3 * i) % scenes.num_scenes();
        plan.samples.push_back(scenes.scene_start(scene) + scenes.scene_length(scene) - 1);
      }
      const auto t0 = Clock::now();
      const auto batch = training::build_batch(trainer.dataset(), plan, lo);
      const double d = since(t0);
      const auto r = trainer.run_step(batch);
      if (i > 0) {
        data_s += d;
        step_s += r.step_s;
        loss_s += r.phases.loss;
        backward_s += r.phases.backward;
        optimizer_s += r.phases.optimizer;
        stages.geometry += r.phases.forward.geometry;
        stages.fusion += r.phases.forward.fusion;
        stages.enhancer += r.phases.forward.enhancer;
        stages.decoder += r.phases.forward.decoder;
      }
    }
    data_s /= steps;
    step_s /= steps;
    std::printf("%4lld %4lld %4lld %10.3f %10.3f %10.2f %10.3f\n", static_cast<long long>(s), static_cast<long long>(b),
                static_cast<long long>(plan.num_frames), data_s, step_s, static_cast<double>(b * s) / step_s,
                peak_resident_gib());
    const double cuda_mib = flexmap::experiment::cuda_peak_mib(trainer.options().device);
    std::printf(
        "     phases s: geometry %.3f fusion %.3f enhancer %.3f decoder %.3f loss %.3f backward %.3f "
        "clip+AdamW %.3f%s\n",
        stages.geometry / steps, stages.fusion / steps, stages.enhancer / steps, stages.decoder / steps, loss_s / steps,
        backward_s / steps, optimizer_s / steps,
        cuda_mib >= 0 ? (" | CUDA peak " + std::to_string(static_cast<int64_t>(cuda_mib)) + " MiB").c_str() : "");
    if (json) {
      std::printf(
          "{\"bench\": \"train_step\", \"device\": \"%s\", \"S\": %lld, \"B\": %lld, \"T\": %lld, \"data_s\": %.4f, "
          "\"step_s\": %.4f, \"frames_per_s\": %.3f, \"peak_rss_gib\": %.3f, \"cuda_peak_gib\": %.3f, "
          "\"activation_checkpointing\": %s, \"bf16\": %s}\n",
          trainer.options().device.c_str(), static_cast<long long>(s), static_cast<long long>(b),
          static_cast<long long>(plan.num_frames), data_s, step_s, static_cast<double>(b * s) / step_s,
          peak_resident_gib(), cuda_mib >= 0 ? cuda_mib / 1024.0 : -1.0,
          trainer.options().train.activation_checkpointing() ? "true" : "false",
          trainer.options().train.bf16() ? "true" : "false");
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"bench_train", "Time training steps of a config per S = V x T.", false, {}};
  spec.options = {{"config", "FILE", "experiment config (default configs/smoke.yaml)", false},
                  {"set", "KEY=VALUE", "override a config value (repeatable)", true},
                  {"sizes", "LIST", "S = V x T values, comma separated (default 2,6,12,24)", false},
                  {"frames-per-batch", "N", "frames per step; B = N / S sequences (default 24)", false},
                  {"steps", "N", "timed steps per S after one warm-up (default 3)", false},
                  {"threads", "N", "intra-op threads (default 0: every hardware thread)", false},
                  {"json", "", "one JSON line per S as well", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run);
}
