// Benchmark of the gradient all-reduce of multi-process training (docs/distributed.md), CPU Gloo
// over loopback (not a unit test):
//   bench_dist [--config configs/flexmap_nuscenes.yaml] [--ranks 2] [--steps 10] [--bucket-mb 25]
//              [--set KEY=VALUE ...]
// Builds the config's model once (model.geometry.random_weights: no checkpoint needed), takes the
// shapes of its trainable parameters, then starts --ranks processes on this host (the --nproc
// launcher) that all-reduce gradients of those shapes as the trainer does (dist::GradientBuckets:
// copy into buckets, sum, copy back) --steps times, and, as the peer, the same bytes as one flat
// tensor with no copies. Rank 0 prints the time per step, the bytes each rank sends and receives
// (a ring all-reduce: 2 (W-1)/W x bytes) and the rate, then what NCCL's ring would take for the
// same bytes on 8 GPUs at a stated bus bandwidth (--nccl-busbw-gbs, default 230: 8 x A100 NVLink).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "bench_args.h"
#include "flexmap/app/experiment_config.h"
#include "flexmap/distributed/communicator.h"
#include "flexmap/distributed/environment.h"
#include "flexmap/distributed/gradient_buckets.h"
#include "flexmap/distributed/launcher.h"
#include "flexmap/model/flexmap.h"

namespace {

using namespace flexmap;
using bench::arg;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One rank: shapes from `shapes_file` (one "d0 d1 ..." line per parameter).
int run_rank(const std::string& shapes_file, int steps, double bucket_mb) {
  std::vector<torch::Tensor> params;
  std::ifstream in(shapes_file);
  for (std::string line; std::getline(in, line);) {
    std::vector<int64_t> shape;
    std::istringstream ss(line);
    for (int64_t d; ss >> d;) shape.push_back(d);
    params.push_back(torch::zeros(shape).requires_grad_(true));
  }
  const auto env = dist::read_dist_env();
  dist::DistOptions o;
  o.bucket_mb(bucket_mb);
  auto comm = dist::Communicator::connect(env, o, torch::Device(torch::kCPU));
  torch::manual_seed(env.rank);
  for (auto& p : params) p.mutable_grad() = torch::randn_like(p);
  dist::GradientBuckets buckets(params, bucket_mb);
  int64_t numel = 0;
  for (const auto& p : params) numel += p.numel();
  std::vector<torch::Tensor> flat = {torch::randn({numel})};
  // Warm-up: the first collectives set up Gloo's pairs and buffers.
  buckets.all_reduce(*comm);
  comm->all_reduce_sum(flat, "warm-up");
  double bucketed = 1e30, bucketed_sum = 0, flat_best = 1e30, flat_sum = 0;
  for (int s = 0; s < steps; ++s) {
    comm->barrier("step start");
    auto t = Clock::now();
    buckets.all_reduce(*comm);
    const double a = since(t);
    comm->barrier("between");
    t = Clock::now();
    comm->all_reduce_sum(flat, "flat");
    const double b = since(t);
    bucketed = std::min(bucketed, a);
    bucketed_sum += a;
    flat_best = std::min(flat_best, b);
    flat_sum += b;
  }
  if (env.rank == 0) {
    const double bytes = static_cast<double>(buckets.bytes()), w = env.world_size;
    const double moved = 2 * (w - 1) / w * bytes;  // a ring all-reduce's traffic per rank
    std::printf("%zu trainable tensors, %.1f M parameters, %.1f MB of float32 gradients, %lld buckets of <= %.0f MB\n",
                params.size(), static_cast<double>(numel) / 1e6, bytes / 1e6,
                static_cast<long long>(buckets.num_buckets()), bucket_mb);
    std::printf(
        "%d ranks (Gloo, loopback), %d steps: bucketed all-reduce %.3f s (best %.3f), one flat tensor %.3f s "
        "(best %.3f); %.2f GB/s of ring traffic per rank (bucketed, best)\n",
        env.world_size, steps, bucketed_sum / steps, bucketed, flat_sum / steps, flat_best, moved / bucketed / 1e9);
    std::printf(
        "{\"ranks\": %d, \"tensors\": %zu, \"parameters\": %lld, \"bytes\": %.0f, \"buckets\": %lld, "
        "\"bucketed_s\": %.4f, \"bucketed_best_s\": %.4f, \"flat_s\": %.4f, \"flat_best_s\": %.4f, "
        "\"ring_gb_per_s\": %.3f}\n",
        env.world_size, params.size(), static_cast<long long>(numel), bytes,
        static_cast<long long>(buckets.num_buckets()), bucketed_sum / steps, bucketed, flat_sum / steps, flat_best,
        moved / bucketed / 1e9);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = std::stoi(arg(argc, argv, "steps", "10"));
  const double bucket_mb = std::stod(arg(argc, argv, "bucket-mb", "25"));
  const std::string shapes = arg(argc, argv, "shapes", "");
  if (!shapes.empty()) return run_rank(shapes, steps, bucket_mb);

  const std::string config = arg(argc, argv, "config", "configs/flexmap_nuscenes.yaml");
  const int ranks = std::stoi(arg(argc, argv, "ranks", "2"));
  const double busbw = std::stod(arg(argc, argv, "nccl-busbw-gbs", "230"));
  std::vector<std::string> overrides = {"model.geometry.random_weights=true"};
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--set") overrides.push_back(argv[i + 1]);
  }
  const auto options = load_experiment_config(config, overrides).options;
  int64_t numel = 0;
  const std::string file = "/tmp/bench_dist_shapes_" + std::to_string(::getpid()) + ".txt";
  {
    const auto t = Clock::now();
    torch::NoGradGuard no_grad;
    model::FlexMap net(options.model());
    std::ofstream out(file);
    for (const auto& p : net->trainable_parameters()) {
      for (const int64_t d : p.sizes()) out << d << " ";
      out << "\n";
      numel += p.numel();
    }
    std::printf("%s: model built in %.1f s, %.2f M trainable parameters\n", config.c_str(), since(t),
                static_cast<double>(numel) / 1e6);
  }
  std::fflush(stdout);
  dist::LaunchOptions lo;
  lo.nproc = ranks;
  const int code = dist::launch_local(
      lo, {argv[0], "--shapes", file, "--steps", std::to_string(steps), "--bucket-mb", std::to_string(bucket_mb)});
  std::remove(file.c_str());
  const double bytes = 4.0 * static_cast<double>(numel);
  std::printf("NCCL ring on 8 GPUs at %.0f GB/s bus bandwidth: 2 x 7/8 x %.1f MB / %.0f GB/s = %.2f ms per step\n",
              busbw, bytes / 1e6, busbw, 2 * 7.0 / 8.0 * bytes / (busbw * 1e9) * 1e3);
  return code;
}
