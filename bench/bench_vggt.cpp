// Benchmarks of the VGGT geometry transformer (not a unit test):
//   bench_vggt forward [--preset 1b|tiny|both] [--height 294] [--width 518] [--frames 1] [--repeats 2]
//                      [--threads 0 (= every hardware thread)] [--device cpu|cuda[:N]] [--bf16] [--json]
//     forward time and achieved GFLOP/s next to this machine's measured matmul rate (fp32 on the
//     CPU; on CUDA a matmul in the forward's precision: bf16 autocast with --bf16, CUDA only);
//     --json adds one JSON line per preset (scripts/gpu_check.sh reads it)
//   bench_vggt save --dir DIR    VGGT-1B random weights -> DIR/model.pt and DIR/model.safetensors
//   bench_vggt load --file PATH  strict load of a VGGT-1B state dict into a fresh module
// FLOPs are counted as VGGT does: (4 + 2 * mlp_ratio) C^2 MACs per token per block (12 C^2 for
// ViT-L) + 2 N^2 C MACs of attention per sequence of N tokens + the patchify conv; 1 MAC = 2 FLOPs.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <torch/cuda.h>
#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/core/threading/blas.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/benchmark_presets.h"
#include "flexmap/experiment/env_info.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/io/torch_zip.h"
#include "flexmap/model/autocast.h"
#include "flexmap/model/vggt/aggregator.h"

using flexmap::model::vggt::Aggregator;
using flexmap::model::vggt::AggregatorOptions;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double cpu_s() {  // CPU time of the whole process (all threads)
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// fp32 matmul GFLOP per CPU-second (2048^3, best of a few): the roof in the units of cpu_s().
double matmul_gflop_per_cpu_s() {
  torch::NoGradGuard no_grad;
  const auto a = torch::randn({2048, 2048}), b = torch::randn({2048, 2048});
  auto c = torch::empty({2048, 2048});
  torch::mm_out(c, a, b);
  double best = 0.0;
  for (int i = 0; i < 5; ++i) {
    const double t0 = cpu_s();
    torch::mm_out(c, a, b);
    best = std::max(best, 2.0 * 2048.0 * 2048.0 * 2048.0 / (cpu_s() - t0) * 1e-9);
  }
  return best;
}

// configs/_base_/geometry/vggt_<name>.yaml, frozen as in FlexMap (a no-grad forward), random weights.
AggregatorOptions preset(const std::string& name) {
  if (name != "1b" && name != "tiny") throw flexmap::usage_error("unknown preset '" + name + "' (1b, tiny)");
  return flexmap::experiment::load_experiment_config(
             "configs/_base_/geometry/vggt_" + name + ".yaml",
             {"run.name=bench", "model.geometry.frozen=true", "model.geometry.random_weights=true"})
      .options.model()
      .geometry();
}

double forward_flops(const AggregatorOptions& o, int64_t b, int64_t s, int64_t h, int64_t w) {
  const double c = static_cast<double>(o.embed_dim());
  const double patches = static_cast<double>((h / o.patch_size()) * (w / o.patch_size()));
  const double frames = static_cast<double>(b * s);
  const double p = 1.0 + o.num_register_tokens() + patches;  // tokens per frame (DINOv2 and aggregator alike)
  auto block = [&](double mlp_ratio, double tokens, double seq_len, double sequences) {
    return 2.0 * ((4.0 + 2.0 * mlp_ratio) * c * c * tokens + 2.0 * seq_len * seq_len * c * sequences);
  };
  double f = 2.0 * frames * patches * 3.0 * o.patch_size() * o.patch_size() * c;  // patchify conv
  f += o.patch_embed().depth() * block(o.patch_embed().mlp_ratio(), frames * p, p, frames);
  f += o.depth() * block(o.mlp_ratio(), frames * p, p, frames);  // frame blocks
  f += o.depth() * block(o.mlp_ratio(), frames * p, static_cast<double>(s) * p, static_cast<double>(b));  // global
  return f;
}

void bench_forward(const flexmap::CommandLine& cli) {
  const std::string which = cli.value("preset").value_or("both");
  const std::string device_name = cli.value("device").value_or("cpu");
  const torch::Device device(device_name);
  const bool bf16 = cli.flag("bf16"), json = cli.flag("json");
  if (bf16 && !device.is_cuda()) throw flexmap::usage_error("--bf16 needs --device cuda (the CPU runs float32)");
  auto sync = [&] {
    if (device.is_cuda()) torch::cuda::synchronize(device.has_index() ? device.index() : -1);
  };
  const auto paper = flexmap::experiment::preset_image_size("paper");
  const int64_t h = cli.positive("height").value_or(paper[0]), w = cli.positive("width").value_or(paper[1]);
  const int64_t s = cli.positive("frames").value_or(1);
  const auto repeats = static_cast<int>(cli.positive("repeats").value_or(2));
  const auto threads = static_cast<int>(cli.non_negative("threads").value_or(0));  // 0 = every hardware thread
  at::set_num_threads(threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()));
  const auto blas = flexmap::threading::detect_blas();
  std::printf("threads %d, BLAS %s, tcmalloc %s\n", at::get_num_threads(), blas.library.c_str(),
              flexmap::experiment::tcmalloc_loaded() ? "yes" : "no");
  std::vector<std::string> presets =
      which == "both" ? std::vector<std::string>{"tiny", "1b"} : std::vector<std::string>{which};
  for (const auto& name : presets) {
    torch::manual_seed(0);
    const double t0 = now_s();
    Aggregator agg(preset(name));
    agg->to(device);
    const double t_init = now_s() - t0;
    const auto images = torch::rand({1, s, 3, h, w}, torch::TensorOptions(device));
    const flexmap::model::CudaBf16Autocast autocast(bf16);
    agg(images);  // warm-up
    sync();
    flexmap::experiment::reset_cuda_peak(device_name);
    // fp32 on the CPU; on CUDA the precision of the forward (TFLOP/s -> GFLOP/s).
    auto roof_now = [&] {
      return device.is_cuda() ? 1e3 * flexmap::experiment::measure_device_matmul_tflops(device_name, bf16)
                              : flexmap::experiment::measure_matmul_gflops(2048, 2.0);
    };
    const double roof_before = roof_now();
    const int runs = name == "tiny" ? std::max(repeats, 20) : repeats;
    double best = 1e30, total = 0.0, best_cpu = 1e30;
    for (int r = 0; r < runs; ++r) {
      const double a = now_s(), ca = cpu_s();
      const auto out = agg(images);
      sync();
      const double dt = now_s() - a;
      best = std::min(best, dt);
      best_cpu = std::min(best_cpu, cpu_s() - ca);
      total += dt;
    }
    const double peak_mib = device.is_cuda() ? flexmap::experiment::cuda_peak_mib(device_name)
                                             : flexmap::peak_resident_mib();  // -1: not measurable
    // The roof is measured right before and after the timed runs (this machine is shared).
    const double roof = 0.5 * (roof_before + roof_now());
    const double gflop = forward_flops(agg->options, 1, s, h, w) * 1e-9;
    if (json) {
      std::printf(
          "{\"bench\": \"vggt_forward\", \"preset\": \"%s\", \"device\": \"%s\", \"bf16\": %s, \"height\": %ld, "
          "\"width\": %ld, \"frames\": %ld, \"init_s\": %.3f, \"best_s\": %.5f, \"mean_s\": %.5f, \"runs\": %d, "
          "\"gflop\": %.2f, \"tflop_per_s\": %.3f, \"roof_tflop_per_s\": %.3f, \"peak_mib\": %.0f}\n",
          name.c_str(), device_name.c_str(), bf16 ? "true" : "false", static_cast<long>(h), static_cast<long>(w),
          static_cast<long>(s), t_init, best, total / runs, runs, gflop, gflop / best * 1e-3, roof * 1e-3, peak_mib);
    }
    if (device.is_cuda()) {
      std::printf(
          "%-4s %ldx%ld x%ld frame(s) on %s%s: forward best %.4f s (mean %.4f s over %d), %.1f GFLOP -> "
          "%.1f TFLOP/s = %.0f%% of the measured %s matmul %.1f TFLOP/s, peak %.0f MiB\n",
          name.c_str(), static_cast<long>(h), static_cast<long>(w), static_cast<long>(s), device_name.c_str(),
          bf16 ? " (bf16 autocast)" : "", best, total / runs, runs, gflop, gflop / best * 1e-3,
          100.0 * gflop / best / roof, bf16 ? "bf16" : "fp32", roof * 1e-3, peak_mib);
      continue;
    }
    std::printf(
        "%-4s %ldx%ld x%ld frame(s): init %.1f s, forward best %.4f s (mean %.4f s over %d), %.1f GFLOP -> "
        "%.1f GFLOP/s = %.0f%% of the measured fp32 matmul %.1f GFLOP/s, peak RSS %.2f GiB\n",
        name.c_str(), static_cast<long>(h), static_cast<long>(w), static_cast<long>(s), t_init, best, total / runs,
        runs, gflop, gflop / best, 100.0 * gflop / best / roof, roof, flexmap::peak_resident_gib());
    // CPU-time view (robust on a shared machine): GFLOP per CPU-second against the matmul's.
    const double roof_cpu = matmul_gflop_per_cpu_s();
    std::printf("     CPU time %.2f s: %.1f GFLOP per CPU-s = %.0f%% of matmul's %.1f GFLOP per CPU-s\n", best_cpu,
                gflop / best_cpu, 100.0 * gflop / best_cpu / roof_cpu, roof_cpu);
  }
}

void bench_save(const flexmap::CommandLine& cli) {
  const std::string dir = cli.value("dir").value_or("/tmp/flexmap_vggt_bench");
  torch::manual_seed(0);
  Aggregator agg(preset("1b"));
  flexmap::io::NamedTensors tensors;
  int64_t bytes = 0;
  for (const auto& p : agg->named_parameters()) {
    tensors.emplace_back("aggregator." + p.key(), p.value());
    bytes += p.value().numel() * 4;
  }
  const size_t own = tensors.size();
  // A few keys of the other heads, as the real model.pt has them (ignored by the prefix).
  tensors.emplace_back("camera_head.trunk.0.attn.qkv.weight", torch::randn({6144, 2048}));
  tensors.emplace_back("depth_head.projects.0.weight", torch::randn({256, 2048, 1, 1}));
  tensors.emplace_back("point_head.scratch.output_conv2.2.weight", torch::randn({4, 32, 1, 1}));
  std::printf("VGGT-1B aggregator: %zu tensors, %.2f GB fp32, + %zu head tensors\n", own, bytes * 1e-9,
              tensors.size() - own);
  for (const std::string ext : {".pt", ".safetensors"}) {
    const double t0 = now_s();
    if (ext == ".pt") {
      flexmap::io::save_torch_zip(dir + "/model.pt", tensors, /*ordered_dict=*/true);  // as torch.save(state_dict())
    } else {
      flexmap::io::save_state_dict(dir + "/model" + ext, tensors);
    }
    std::printf("save %s: %.1f s\n", ext.c_str(), now_s() - t0);
  }
  std::printf("peak RSS %.2f GiB\n", flexmap::peak_resident_gib());
}

void bench_load(const flexmap::CommandLine& cli) {
  const auto path = cli.value("file");
  if (!path) throw flexmap::usage_error("load needs --file PATH");
  const std::string file = *path;
  auto options = preset("1b");
  options.checkpoint(file);
  double t0 = now_s();
  Aggregator agg(options);  // construction (no random init) + strict load
  const double t_total = now_s() - t0;
  const double rss = flexmap::peak_resident_gib();
  t0 = now_s();
  agg->load_checkpoint(file);  // the load alone, into the existing module
  std::printf(
      "load %s: construct + strict load %.1f s, peak RSS %.2f GiB; strict load alone %.1f s; "
      "peak RSS %.2f GiB\n",
      file.c_str(), t_total, rss, now_s() - t0, flexmap::peak_resident_gib());
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"bench_vggt", "Benchmarks of the VGGT geometry transformer.", false, {}};
  spec.commands = {{"forward", "forward time and GFLOP/s next to the machine's matmul rate"},
                   {"save", "VGGT-1B random weights -> DIR/model.pt and DIR/model.safetensors"},
                   {"load", "strict load of a VGGT-1B state dict into a fresh module"}};
  spec.options = {{"preset", "1b|tiny|both", "forward: the transformer (default both)", false},
                  {"height", "H", "forward: image height (default: the paper's)", false},
                  {"width", "W", "forward: image width (default: the paper's)", false},
                  {"frames", "S", "forward: frames of the sequence (default 1)", false},
                  {"repeats", "N", "forward: timed repeats after one warm-up (default 2)", false},
                  {"threads", "N", "forward: intra-op threads (default 0: every hardware thread)", false},
                  {"device", "DEV", "forward: cpu, cuda or cuda:N (default cpu)", false},
                  {"bf16", "", "forward: bf16 autocast (CUDA only)", false},
                  {"json", "", "forward: one JSON line per preset as well", false},
                  {"dir", "DIR", "save: the folder (default /tmp/flexmap_vggt_bench)", false},
                  {"file", "PATH", "load: the state dict", false}};
  return flexmap::experiment::run_app(spec, argc, argv, [](flexmap::experiment::AppContext& ctx) {
    const auto& cli = ctx.cli;
    if (cli.command() == "forward") bench_forward(cli);
    if (cli.command() == "save") bench_save(cli);
    if (cli.command() == "load") bench_load(cli);
    return 0;
  });
}
