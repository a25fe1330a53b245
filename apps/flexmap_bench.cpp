// flexmap_bench: inference speed of FlexMap per camera configuration (docs/deployment.md).
// Per preset (tiny, paper: random weights), device (CPU; CUDA with bf16 autocast when present) and
// configuration (V views, T frames): warm-up forwards (1; 3 for an export, whose TorchScript
// executor optimises during its first runs), then `repeats` timed ones of the whole
// inference path (model + top-k decoding; images already on the device, no data loading), the
// device synchronised before the clock stops. Prints a table and one JSON line per configuration
// (frames/s = model calls per second, each giving the V views' maps of the latest frame), with
// the share of each stage (geometry, fusion, enhancer, decoder) and the peak memory. --model
// benchmarks an exported file instead (its own configurations only).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <torch/cuda.h>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/core/text.h"
#include "flexmap/deploy/inference_model.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/benchmark_presets.h"
#include "flexmap/experiment/env_info.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/inference/predict.h"
#include "flexmap/model/autocast.h"
#include "flexmap/model/flexmap.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
using Clock = std::chrono::steady_clock;

void sync(const torch::Device& d) {
  if (d.is_cuda()) torch::cuda::synchronize(d.index());
}

struct Row {
  std::string preset, device;
  int64_t views = 0, frames = 0;
  double best_s = 0, mean_s = 0;
  model::StageTimes stages;  // of the best run (eager only)
  double peak_mib = 0;
};

void print_row(const Row& r, bool exported) {
  const double fps = 1.0 / r.best_s;
  const double total = std::max(1e-12, r.stages.total());
  if (exported) {
    std::printf("%-6s %-5s %3lld %3lld | %9.4f %9.4f | %8.2f | %28s | %8.0f\n", r.preset.c_str(), r.device.c_str(),
                static_cast<long long>(r.views), static_cast<long long>(r.frames), r.best_s, r.mean_s, fps,
                "(one traced graph)", r.peak_mib);
  } else {
    std::printf("%-6s %-5s %3lld %3lld | %9.4f %9.4f | %8.2f | %5.1f%% %5.1f%% %5.1f%% %5.1f%% | %8.0f\n",
                r.preset.c_str(), r.device.c_str(), static_cast<long long>(r.views), static_cast<long long>(r.frames),
                r.best_s, r.mean_s, fps, 100 * r.stages.geometry / total, 100 * r.stages.fusion / total,
                100 * r.stages.enhancer / total, 100 * r.stages.decoder / total, r.peak_mib);
  }
  std::printf(
      "{\"preset\": \"%s\", \"device\": \"%s\", \"views\": %lld, \"frames\": %lld, \"best_s\": %.5f, \"mean_s\": %.5f, "
      "\"frames_per_s\": %.3f, \"geometry_s\": %.5f, \"fusion_s\": %.5f, \"enhancer_s\": %.5f, \"decoder_s\": %.5f, "
      "\"peak_mib\": %.0f}\n",
      r.preset.c_str(), r.device.c_str(), static_cast<long long>(r.views), static_cast<long long>(r.frames), r.best_s,
      r.mean_s, fps, r.stages.geometry, r.stages.fusion, r.stages.enhancer, r.stages.decoder, r.peak_mib);
  std::fflush(stdout);
}

int run_bench(AppContext& ctx) {
  const auto& cli = ctx.cli;
  const auto presets = cli.list("preset").value_or(std::vector<std::string>{"tiny", "paper"});
  const auto views = cli.positive_list("views").value_or(std::vector<int64_t>{1, 2, 6});
  const auto frames = cli.positive_list("frames").value_or(std::vector<int64_t>{1, 3});
  const int64_t repeats = cli.positive("repeats").value_or(3);
  std::vector<std::string> device_names = {"cpu"};
  if (torch::cuda::is_available()) device_names.push_back("cuda");
  if (const auto d = cli.list("devices")) device_names = *d;
  std::vector<torch::Device> devices;
  for (const std::string& dev : device_names) {
    try {
      devices.emplace_back(dev);
    } catch (const std::exception&) {
      throw usage_error("--devices: expected cpu, cuda or cuda:N, got '" + dev + "'");
    }
    if (devices.back().is_cuda() && !torch::cuda::is_available()) throw usage_error("--devices: no CUDA device here");
  }
  const auto model_path = cli.value("model");
  for (const std::string& preset : presets) {
    if (preset != "tiny" && preset != "paper")
      throw usage_error("--preset: expected tiny and/or paper, got '" + preset + "'");
  }

  std::printf("%-6s %-5s %3s %3s | %9s %9s | %8s | %6s %6s %6s %6s | %8s\n", "preset", "dev", "V", "T", "best s",
              "mean s", "frames/s", "geom", "fusion", "enh", "dec", "peak MiB");
  for (const std::string& preset : model_path ? std::vector<std::string>{"export"} : presets) {
    const auto bench = benchmark_preset(preset == "export" ? "tiny" : preset);
    const auto& config = bench.options;
    deploy::ExportSettings settings;
    settings.height = bench.image_size[0];
    settings.width = bench.image_size[1];
    for (const torch::Device& device : devices) {
      const std::string dev = device.str();
      std::optional<deploy::InferenceModel> exported;
      model::FlexMap net{nullptr};
      if (model_path) {
        exported = deploy::InferenceModel::open(*model_path, config.model(), settings, device);
        if (!exported->exported()) {
          throw usage_error("--model: " + *model_path +
                            " is not an exported model (benchmark checkpoints with --preset)");
        }
        settings = exported->settings();
      } else {
        torch::manual_seed(0);
        net = model::FlexMap(config.model());
        net->to(device);
        net->eval();
        net->set_bf16(device.is_cuda(), false);  // eval.bf16 on CUDA: the geometry transformer in bf16
      }
      std::vector<deploy::ExportTarget> targets;
      for (const int64_t t : frames) {
        for (const int64_t v : views) targets.push_back({v, t});
      }
      if (model_path) targets = settings.targets;
      for (const deploy::ExportTarget& target : targets) {
        const auto images = torch::rand({1, target.views * target.frames, 3, settings.height, settings.width},
                                        torch::TensorOptions().device(device));
        const auto ids = model::time_major_ids(target.views, target.frames);
        const auto stream_ids = ids.stream_ids.to(device), time_ids = ids.time_ids.to(device);
        reset_peak_resident();
        reset_cuda_peak(dev);
        Row row{preset, dev, target.views, target.frames, 1e30, 0, {}, 0};
        // TorchScript's profiling executor specialises and optimises the graph during its first
        // runs (the second one took 3.9 s instead of 0.17 s here): an export warms up 3 times.
        const int64_t warmup = cli.positive("warmup").value_or(exported ? 3 : 1);
        for (int64_t r = 1 - warmup; r <= repeats; ++r) {  // r <= 0 warms up
          torch::NoGradGuard no_grad;
          const model::CudaBf16Autocast bf16(exported && device.is_cuda());  // the eager model: set_bf16
          model::StageTimes st;
          sync(device);
          const auto t0 = Clock::now();
          if (exported) {
            exported->run(images, target);
          } else {
            const auto out = net->forward_timed(images, stream_ids, time_ids, &st);
            const int64_t last = out.logits.size(0) - 1, v = target.views, s0 = (target.frames - 1) * v;
            inference::decode_top_k(out.logits[last][0].narrow(0, s0, v),
                                    out.points[last][0].narrow(0, s0, v).to(torch::kFloat32), settings.top_k,
                                    settings.bev_range);
          }
          sync(device);
          const double s = std::chrono::duration<double>(Clock::now() - t0).count();
          if (r <= 0) continue;
          row.mean_s += s / static_cast<double>(repeats);
          if (s < row.best_s) {
            row.best_s = s;
            row.stages = st;
          }
        }
        row.peak_mib = device.is_cuda() ? cuda_peak_mib(dev) : peak_resident_mib();  // CUDA: -1 without CUDA stats
        print_row(row, exported.has_value());
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_bench",
                        "Inference speed per camera configuration (frames/s, stage shares, peak memory; JSON lines).",
                        /*uses_config=*/false,
                        {}};
  spec.options = {{"preset", "LIST", "tiny and/or paper (random weights; default tiny,paper)", false},
                  {"views", "LIST", "numbers of views (default 1,2,6)", false},
                  {"frames", "LIST", "numbers of frames T (default 1,3)", false},
                  {"devices", "LIST", "cpu and/or cuda (default: cpu, and cuda when present)", false},
                  {"repeats", "N", "timed runs after the warm-up (default 3)", false},
                  {"warmup", "N", "untimed runs first (default 1; 3 for an exported model)", false},
                  {"model", "FILE", "benchmark an exported model instead (its configurations)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run_bench);
}
