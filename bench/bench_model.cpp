// Benchmark of the FlexMap forward pass per stage (not a unit test):
//   bench_model [--preset tiny|paper] [--views 1,2,6] [--frames 1,3] [--height H] [--width W]
//               [--repeats 2] [--threads 0 (= every hardware thread)] [--train] [--profile trace.json]
// Prints, per (V, T), the wall time of geometry / fusion / enhancer / decoder (best of `repeats`
// after one warm-up) and the share of the non-backbone parts. --train times forward + backward of
// a scalar loss instead (tiny preset). Sizes: tiny = configs/_base_/model/flexmap_tiny.yaml at
// the tiny image size, paper = configs/_base_/model/flexmap_paper.yaml (VGGT-1B, random weights) at
// the paper's (bench_presets.h: 112 x 196 and 294 x 518).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include "flexmap/experiment/app.h"
#include "flexmap/experiment/benchmark_presets.h"
#include "flexmap/model/flexmap.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;

int run(AppContext& ctx) {
  const auto& cli = ctx.cli;
  const std::string preset = cli.value("preset").value_or("tiny");
  const auto bench = benchmark_preset(preset);
  const auto views = cli.positive_list("views").value_or(std::vector<int64_t>{1, 2, 6});
  const auto frames = cli.positive_list("frames").value_or(std::vector<int64_t>{1, 3});
  const int64_t h = cli.positive("height").value_or(bench.image_size[0]);
  const int64_t w = cli.positive("width").value_or(bench.image_size[1]);
  const auto repeats = static_cast<int>(cli.non_negative("repeats").value_or(2));
  auto threads = static_cast<int>(cli.non_negative("threads").value_or(0));
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(threads);
  const bool train = cli.flag("train");
  const std::string profile = cli.value("profile").value_or("");  // chrome trace of the last repeat

  torch::manual_seed(0);
  model::FlexMap net(bench.options.model());
  if (train) {
    net->train();
  } else {
    net->eval();
  }
  std::printf("bench_model: preset %s (%s), image %lldx%lld, %d threads, %s\n", preset.c_str(),
              bench.model_config.c_str(), static_cast<long long>(h), static_cast<long long>(w), threads,
              train ? "forward + backward" : "forward");
  std::printf("%4s %3s %4s | %9s %9s %9s %9s | %9s | %s\n", "V", "T", "S", "geometry", "fusion", "enhancer", "decoder",
              "total s", "fusion+enhancer+decoder share");
  for (const int64_t t : frames) {
    for (const int64_t v : views) {
      const auto ids = model::time_major_ids(v, t);
      const auto images = torch::rand({1, v * t, 3, h, w});
      model::StageTimes best;
      double best_total = 1e30;
      for (int r = 0; r <= repeats; ++r) {  // r = 0 warms up
        model::StageTimes st;
        std::unique_ptr<torch::autograd::profiler::RecordProfile> rec;
        if (!profile.empty() && r == repeats) rec = std::make_unique<torch::autograd::profiler::RecordProfile>(profile);
        const auto t0 = std::chrono::steady_clock::now();
        if (train) {
          const auto out = net->forward_timed(images, ids.stream_ids, ids.time_ids, &st);
          (out.logits.sum() + out.points.sum()).backward();
          net->zero_grad();
        } else {
          torch::NoGradGuard ng;
          net->forward_timed(images, ids.stream_ids, ids.time_ids, &st);
        }
        rec.reset();
        const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if ((r > 0 || repeats == 0) && total < best_total) {  // --repeats 0: the first run, no warm-up
          best_total = total;
          best = st;
        }
      }
      const double rest = best.fusion + best.enhancer + best.decoder;
      std::printf("%4lld %3lld %4lld | %9.4f %9.4f %9.4f %9.4f | %9.4f | %.1f%%\n", static_cast<long long>(v),
                  static_cast<long long>(t), static_cast<long long>(v * t), best.geometry, best.fusion, best.enhancer,
                  best.decoder, best_total, 100.0 * rest / std::max(1e-12, best.total()));
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"bench_model", "Time the FlexMap forward pass (or forward + backward) per stage.", false, {}};
  spec.options = {{"preset", "tiny|paper", "model and image size (default tiny)", false},
                  {"views", "LIST", "numbers of views, comma separated (default 1,2,6)", false},
                  {"frames", "LIST", "numbers of frames T, comma separated (default 1,3)", false},
                  {"height", "H", "image height (default: the preset's)", false},
                  {"width", "W", "image width (default: the preset's)", false},
                  {"repeats", "N", "timed repeats after one warm-up, best kept (default 2; 0: one cold run)", false},
                  {"threads", "N", "intra-op threads (default 0: every hardware thread)", false},
                  {"train", "", "forward + backward of a scalar loss instead of the forward", false},
                  {"profile", "FILE", "write a chrome trace of the last repeat", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run);
}
