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
//
// --overlap (docs/experiments/overlap.md): each rank instead runs the config's real model (random
// weights, --threads intra-op threads, default cores / ranks) forward and backward on random
// images, --views x --frames per sequence and --sequences per rank (default: front_back, T = 1,
// 3 sequences = the smoke step's 6 frames per rank), and times, per step and in rotating order,
// backward alone (no collective: the floor), then for each size of --bucket-mb (a list, default
// 25,1) backward then the bucketed all-reduce (the trainer's default) and the all-reduce
// overlapped with backward (dist.overlap).
// Each way is timed from a barrier after the forward to a barrier after the summed gradients (the
// slower rank's time; the forward, the same in the three, is printed apart), median over the steps.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <torch/torch.h>

#include "flexmap/distributed/communicator.h"
#include "flexmap/distributed/environment.h"
#include "flexmap/distributed/gradient_buckets.h"
#include "flexmap/distributed/launcher.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/model/flexmap.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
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
  dist::GradientBuckets buckets(params, bucket_mb, /*overlap=*/false, comm->world_size());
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

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct OverlapArgs {
  std::string config;
  std::vector<std::string> overrides;
  int steps = 10, threads = 1;
  int64_t views = 2, frames = 1, sequences = 3;
  std::vector<double> bucket_mb = {25};
};

// One rank of the overlap study: forward + backward of the real model; per step, backward alone,
// then for each bucket size backward then all-reduce, and overlapped, in rotating order.
int run_overlap_rank(const OverlapArgs& a) {
  torch::set_num_threads(a.threads);
  const auto options = load_experiment_config(a.config, a.overrides).options;
  torch::manual_seed(0);  // the same weights on every rank
  model::FlexMap net(options.model());
  net->train();
  const auto env = dist::read_dist_env();
  auto comm = dist::Communicator::connect(env, dist::DistOptions(), torch::Device(torch::kCPU));
  const auto params = net->trainable_parameters();
  struct Way {
    std::string name;
    std::unique_ptr<dist::GradientBuckets> buckets;  // null: backward alone
    std::vector<double> forward, total, reduce;      // per step
    int64_t early = 0;                               // buckets started during backward, summed
  };
  std::vector<Way> ways;
  ways.push_back({"backward alone (no collective)", nullptr, {}, {}, {}});
  for (const double mb : a.bucket_mb) {
    for (const bool overlap : {false, true}) {
      auto buckets = std::make_unique<dist::GradientBuckets>(params, mb, overlap, comm->world_size());
      char name[96];
      std::snprintf(name, sizeof(name), "%s, %lld x <= %g MB", overlap ? "overlapped" : "then all-reduce",
                    static_cast<long long>(buckets->num_buckets()), mb);
      ways.push_back({name, std::move(buckets), {}, {}, {}});
    }
  }
  const auto size = options.data().image_size();
  const auto ids = model::time_major_ids(a.views, a.frames);
  torch::manual_seed(1 + env.rank);
  const auto images = torch::rand({a.sequences, a.views * a.frames, 3, size[0], size[1]});
  const size_t n = ways.size();
  for (int s = 0; s <= a.steps; ++s) {  // s = 0 warms up
    for (size_t k = 0; k < n; ++k) {
      Way& way = ways[(static_cast<size_t>(s) + k) % n];
      for (auto& p : params) p.mutable_grad() = torch::Tensor();
      comm->barrier("step start");
      const auto f = Clock::now();
      const auto out = net->forward(images, ids.stream_ids, ids.time_ids);
      auto loss = out.logits.pow(2).mean() + out.points.mean();
      if (out.pv_seg.defined()) loss = loss + out.pv_seg.pow(2).mean();
      const double forward_s = since(f);
      comm->barrier("backward start");  // the same start on both ranks, whatever the forward took
      const auto t = Clock::now();
      if (way.buckets) way.buckets->arm(*comm);
      loss.backward();
      const auto r = Clock::now();
      if (way.buckets) way.buckets->all_reduce(*comm);
      const double reduce_s = since(r);
      comm->barrier("step end");  // the slower rank's time in every way, the floor included
      if (s == 0) continue;
      way.forward.push_back(forward_s);
      way.total.push_back(since(t));
      way.reduce.push_back(reduce_s);
      if (way.buckets) way.early += way.buckets->started_during_backward();
    }
  }
  if (env.rank == 0) {
    std::printf(
        "%d ranks x %d threads, %lld sequences x %lld views x %lld frames of %lldx%lld per rank, "
        "%zu trainable tensors (%.1f MB of gradients), %d steps; medians over the steps\n",
        env.world_size, a.threads, static_cast<long long>(a.sequences), static_cast<long long>(a.views),
        static_cast<long long>(a.frames), static_cast<long long>(size[0]), static_cast<long long>(size[1]),
        params.size(), static_cast<double>(ways.back().buckets->bytes()) / 1e6, a.steps);
    const double floor = median(ways[0].total);
    std::printf("  %-36s %12s %12s %14s %12s %10s\n", "way", "backward +", "beyond the", "after backward", "started in",
                "forward");
    std::printf("  %-36s %12s %12s %14s %12s %10s\n", "", "all-reduce s", "floor s", "s", "backward", "s");
    for (const auto& w : ways) {
      std::printf("  %-36s %12.4f %12.4f %14.4f %12.1f %10.4f\n", w.name.c_str(), median(w.total),
                  median(w.total) - floor, median(w.reduce), static_cast<double>(w.early) / a.steps, median(w.forward));
    }
    std::printf("{\"ranks\": %d, \"threads\": %d, \"frames_per_rank\": %lld, \"floor_s\": %.4f", env.world_size,
                a.threads, static_cast<long long>(a.sequences * a.views * a.frames), floor);
    for (size_t i = 1; i < n; ++i) std::printf(", \"%s\": %.4f", ways[i].name.c_str(), median(ways[i].total));
    std::printf("}\n");
  }
  return 0;
}

int run(AppContext& ctx, int argc, char** argv) {
  const auto& cli = ctx.cli;
  const auto steps = static_cast<int>(cli.positive("steps").value_or(10));
  // --overlap takes a list of bucket sizes, the plain benchmark (and its ranks) one.
  const bool overlap = cli.flag("overlap");
  const auto bucket_list = cli.number_list("bucket-mb");
  const double bucket_mb = overlap ? 0.0 : cli.number("bucket-mb").value_or(25);
  const auto shapes = cli.value("shapes");
  if (shapes) return run_rank(*shapes, steps, bucket_mb);

  const std::string config = cli.value("config").value_or("configs/flexmap_nuscenes.yaml");
  const auto ranks = static_cast<int>(cli.positive("ranks").value_or(2));
  const double busbw = cli.number("nccl-busbw-gbs").value_or(230);
  std::vector<std::string> overrides = {"model.geometry.random_weights=true"};
  for (const auto& o : cli.values("set")) overrides.push_back(o);
  if (overlap) {
    OverlapArgs a;
    a.config = config;
    a.overrides = overrides;
    a.steps = steps;
    a.bucket_mb = bucket_list.value_or(std::vector<double>{25, 1});
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    a.threads = static_cast<int>(cli.positive("threads").value_or(std::max(1, cores / ranks)));
    a.views = cli.positive("views").value_or(2);
    a.frames = cli.positive("frames").value_or(1);
    a.sequences = cli.positive("sequences").value_or(3);
    if (dist::read_dist_env().distributed()) return run_overlap_rank(a);
    dist::LaunchSettings lo;
    lo.nproc = ranks;
    std::vector<std::string> child(argv, argv + argc);
    return dist::launch_local(lo, child);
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
  dist::LaunchSettings lo;
  lo.nproc = ranks;
  const int code = dist::launch_local(
      lo, {argv[0], "--shapes", file, "--steps", std::to_string(steps), "--bucket-mb", std::to_string(bucket_mb)});
  std::remove(file.c_str());
  const double bytes = 4.0 * static_cast<double>(numel);
  std::printf("NCCL ring on 8 GPUs at %.0f GB/s bus bandwidth: 2 x 7/8 x %.1f MB / %.0f GB/s = %.2f ms per step\n",
              busbw, bytes / 1e6, busbw, 2 * 7.0 / 8.0 * bytes / (busbw * 1e9) * 1e3);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{
      "bench_dist", "Time the gradient all-reduce of multi-process training (CPU Gloo, loopback).", false, {}};
  spec.options = {
      {"config", "FILE",
       "experiment config whose trainable parameters are summed (default configs/flexmap_nuscenes.yaml)", false},
      {"set", "KEY=VALUE", "override a config value (repeatable)", true},
      {"ranks", "N", "processes (default 2)", false},
      {"steps", "N", "timed steps (default 10)", false},
      {"bucket-mb", "MB", "bucket size (--overlap: a comma list, default 25,1; else default 25)", false},
      {"nccl-busbw-gbs", "G", "bus bandwidth of the NCCL estimate for 8 GPUs (default 230)", false},
      {"overlap", "", "time backward, the bucketed all-reduce and the overlapped one on the real model", false},
      {"threads", "N", "--overlap: intra-op threads per rank (default cores / ranks)", false},
      {"views", "V", "--overlap: views per sequence (default 2)", false},
      {"frames", "T", "--overlap: frames per sequence (default 1)", false},
      {"sequences", "B", "--overlap: sequences per rank (default 3)", false},
      {"shapes", "FILE", "(internal) one rank of the plain benchmark, parameter shapes from FILE", false}};
  return flexmap::experiment::run_app(spec, argc, argv,
                                      [&](flexmap::experiment::AppContext& ctx) { return run(ctx, argc, argv); });
}
