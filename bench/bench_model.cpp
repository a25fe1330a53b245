// Benchmark of the FlexMap forward pass per stage (not a unit test):
//   bench_model [--preset tiny|paper] [--views 1,2,6] [--frames 1,3] [--height H] [--width W]
//               [--repeats 2] [--threads 0 (= every hardware thread)] [--train] [--profile trace.json]
// Prints, per (V, T), the wall time of geometry / fusion / enhancer / decoder (best of `repeats`
// after one warm-up) and the share of the non-backbone parts. --train times forward + backward of
// a scalar loss instead (tiny preset). Sizes: tiny = configs/_base_/model/flexmap_tiny.yaml at
// 112 x 196, paper = configs/_base_/model/flexmap_paper.yaml (VGGT-1B, random weights) at 294 x 518.
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include "bench_args.h"
#include "flexmap/core/threading/runtime_env.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/model/flexmap.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
using bench::arg;
using bench::has_flag;
using bench::parse_list;

}  // namespace

int main(int argc, char** argv) {
  flexmap::threading::apply_runtime_env(argc, argv);
  const std::string preset = arg(argc, argv, "preset", "tiny");
  const bool paper = preset == "paper";
  const auto views = parse_list(arg(argc, argv, "views", "1,2,6"));
  const auto frames = parse_list(arg(argc, argv, "frames", "1,3"));
  const int64_t h = std::stoll(arg(argc, argv, "height", paper ? "294" : "112"));
  const int64_t w = std::stoll(arg(argc, argv, "width", paper ? "518" : "196"));
  const int repeats = std::stoi(arg(argc, argv, "repeats", "2"));
  int threads = std::stoi(arg(argc, argv, "threads", "0"));
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(threads);
  const bool train = has_flag(argc, argv, "train");
  const std::string profile = arg(argc, argv, "profile", "");  // chrome trace of the last repeat

  const std::string fragment =
      paper ? "configs/_base_/model/flexmap_paper.yaml" : "configs/_base_/model/flexmap_tiny.yaml";
  // Random weights: the benchmark times the computation, which does not depend on them.
  auto options =
      load_experiment_config(fragment, {"run.name=bench", "model.geometry.random_weights=true"}).options.model();
  torch::manual_seed(0);
  model::FlexMap net(options);
  if (train) {
    net->train();
  } else {
    net->eval();
  }
  std::printf("bench_model: preset %s (%s), image %lldx%lld, %d threads, %s\n", preset.c_str(), fragment.c_str(),
              static_cast<long long>(h), static_cast<long long>(w), threads, train ? "forward + backward" : "forward");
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
