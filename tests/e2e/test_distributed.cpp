// Multi-process training and evaluation as users run them (docs/distributed.md), on CPU Gloo over
// loopback: 2 ranks end where one process ends (the all-reduce overlapped with backward or after it), resume across
// world sizes, 2-rank evaluation equals 1-rank, a killed or hung rank ends the run with the collective's error, SIGTERM
// stops every rank at the same step, and torchrun launches flexmap_train (when python3 has torch).
#include <signal.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "flexmap/distributed/store_server.h"
#include "flexmap/io/state_dict.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/processes.h"

namespace fs = std::filesystem;
using flexmap::testing::latest_step;
using flexmap::testing::read_text;
using flexmap::testing::run;
using flexmap::testing::spawn;
using flexmap::testing::wait_for;
using flexmap::testing::wait_for_step;

namespace {

// Every process with one BLAS thread, as the --nproc launcher gives its ranks on 2 cores: GEMMs
// split over another number of threads round differently. (Under ctest the test binary applies
// its one BLAS thread in place, so its children would otherwise take every core.)
std::string app(const std::string& name) {
  return "env OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 " + std::string(FLEXMAP_APP_DIR) + "/" + name;
}

// The smoke recipe, small and deterministic: front / back, T = 1, `frames` sequences per rank and
// step (a step of 2 ranks x 2 holds the 4 of one process x 4), one intra-op thread per process, no
// evaluation, the lr not scaled by the batch (the smoke config's reference_batch 0).
std::string train_args(const std::string& wd, int64_t max_iters, const std::string& extra = "", int frames = 2) {
  return "--config configs/smoke.yaml --set data.synthetic.num_train_samples=40 --set "
         "data.synthetic.frames_per_scene=5 --set train.camera_configs=[front,back] --set train.num_frames=[1] "
         "--set train.camera_config_weights.all6=null --set train.frames_per_batch=" +
         std::to_string(frames) +
         " --set run.num_threads=1 "
         "--set train.max_iters=5 --set train.log_interval=1 --set train.checkpoint_interval=1 --max-iters " +
         std::to_string(max_iters) + " --no-eval --work-dir " + wd + " " + extra;
}

std::string model_of(const std::string& wd, int64_t step) {
  return wd + "/checkpoints/iter_" + std::to_string(step) + "/model.pt";
}

// The mean losses of train_log.jsonl, one per step.
std::vector<double> losses(const std::string& wd) {
  std::vector<double> out;
  std::istringstream in(read_text(wd + "/train_log.jsonl"));
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line).at("loss").get<double>());
  return out;
}

// Settings under which parameters show how well the gradients agree:
// - AdamW's eps = 1 makes an update smooth in its gradient (lr g / (|g| + 1)); the default 1e-8
//   turns any gradient far above 1e-8 into +-lr, whatever float32 rounding did to it;
// - no direction loss: at initialisation the predicted points of a polyline nearly coincide, and
//   1 - cos of their tiny segments turns float32 rounding (batches of 4 against 2 sequences run
//   different GEMM shapes) into 0.2 % of the term (docs/distributed.md, section 6).
const std::string kSmooth = "--set train.optimizer.eps=1.0 --set train.loss.dir_weight=0";

// One process x 4 sequences, 5 steps: the reference the multi-process runs are compared with (run
// once per optimiser setting).
const std::string& reference_run(const std::string& optimiser = kSmooth) {
  static std::map<std::string, std::string> runs;
  auto it = runs.find(optimiser);
  if (it == runs.end()) {
    const std::string dir = flexmap::testing::temp_dir("dist_reference_" + std::to_string(runs.size()));
    const auto r = run(app("flexmap_train") + " " + train_args(dir, 5, optimiser, 4), dir + ".log");
    INFO(r.second);
    REQUIRE(r.first == 0);
    it = runs.emplace(optimiser, dir).first;
  }
  return it->second;
}

// The environment of rank `rank` of 2 meeting at a store on `port` (as torchrun's agent does).
std::string rank_env(int rank, int port) {
  return "RANK=" + std::to_string(rank) + " LOCAL_RANK=" + std::to_string(rank) +
         " WORLD_SIZE=2 LOCAL_WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) +
         " TORCHELASTIC_USE_AGENT_STORE=True ";
}

// `--resume` of the interrupted run in `wd` (its schedule 1000 steps long) for one step past
// `last`, launched as `launch` says ("" for one process) with `frames` sequences per process: it
// succeeds and writes that step's checkpoint.
void check_resumes_one_step(const std::string& wd, int64_t last, const std::string& launch, int frames) {
  const auto r =
      run(app("flexmap_train") + " " + launch + train_args(wd, last + 1, "--set train.max_iters=1000 --resume", frames),
          wd + ".r.log");
  INFO(r.second);
  CHECK(r.first == 0);
  CHECK(latest_step(wd) == last + 1);
}

}  // namespace

// Every parameter of two state dicts with the same keys: the largest |a - b| and how many differ
// by more than `tolerance`.
struct Difference {
  double largest = 0;
  int64_t beyond = 0, total = 0;
};
Difference compare_models(const std::string& a, const std::string& b, double tolerance) {
  const auto x = flexmap::io::read_state_dict(a), y = flexmap::io::read_state_dict(b);
  REQUIRE(x.size() == y.size());
  Difference d;
  for (size_t i = 0; i < x.size(); ++i) {
    REQUIRE(x[i].first == y[i].first);
    const auto diff = (x[i].second.to(torch::kFloat64) - y[i].second.to(torch::kFloat64)).abs();
    d.largest = std::max(d.largest, diff.max().item<double>());
    d.beyond += (diff > tolerance).sum().item<int64_t>();
    d.total += diff.numel();
  }
  return d;
}

TEST_CASE("2 ranks x 2 sequences for 5 steps end with the parameters of 1 process x 4", "[e2e][distributed]") {
  // The two runs sum the batch in a different order (one GEMM over 4 sequences against two over 2
  // and the all-reduce), which moves the gradients by float32 rounding only.
  const std::string one = reference_run();
  const std::string two = flexmap::testing::temp_dir("dist_two_smooth");
  const auto r = run(app("flexmap_train") + " --nproc 2 " + train_args(two, 5, kSmooth), two + ".log");
  INFO(r.second);
  REQUIRE(r.first == 0);
  CHECK_THAT(r.second, Catch::Contains("distributed: 2 ranks, gradients all-reduced in 1 buckets (4.8 MB per step, "
                                       "gloo, overlapped with backward)"));
  const auto d = compare_models(model_of(one, 5), model_of(two, 5), 1e-6);
  INFO("largest parameter difference " << d.largest);
  CHECK(d.largest <= 1e-6);
  // Rank 0 alone wrote the log: one line per step, the losses of the whole step.
  const auto a = losses(one), b = losses(two);
  REQUIRE(a.size() == 5);
  REQUIRE(b.size() == 5);
  for (size_t i = 0; i < a.size(); ++i) CHECK(b[i] == Approx(a[i]).epsilon(1e-6));
  CHECK(fs::exists(two + "/log.txt"));

  // The all-reduce after backward (dist.overlap false) in 5 buckets sums the same gradients as the
  // default, overlapped with backward: the same parameters, bit for bit.
  const std::string after = flexmap::testing::temp_dir("dist_two_after_backward");
  const auto o = run(app("flexmap_train") + " --nproc 2 " + train_args(after, 5, kSmooth) +
                         " --set dist.overlap=false --set dist.bucket_mb=1",
                     after + ".log");
  INFO(o.second);
  REQUIRE(o.first == 0);
  CHECK_THAT(o.second, Catch::Contains("in 5 buckets (4.8 MB per step, gloo)"));
  const auto e = compare_models(model_of(two, 5), model_of(after, 5), 0);
  CHECK(e.largest == 0);
  fs::remove_all(two);
  fs::remove_all(after);
}

TEST_CASE("with the shipped recipe the 2-rank run stays within Adam's amplification of rounding",
          "[e2e][distributed]") {
  // eps = 1e-8 and the direction loss on: a gradient that rounding moves across zero moves its
  // parameter by up to 2 lr per step, so no parameter may differ by more than 2 lr x 5 steps, and
  // the losses agree to the direction term's rounding.
  const std::string one = reference_run("");
  const std::string two = flexmap::testing::temp_dir("dist_two");
  const auto r = run(app("flexmap_train") + " --nproc 2 " + train_args(two, 5), two + ".log");
  INFO(r.second);
  REQUIRE(r.first == 0);
  const auto d = compare_models(model_of(one, 5), model_of(two, 5), 1e-6);
  INFO(d.beyond << " of " << d.total << " parameters differ by more than 1e-6, the largest by " << d.largest);
  CHECK(d.largest <= 2 * 2e-4 * 5);  // the smoke lr warms up from 5e-4 / 3: below 2e-4 in 5 steps
  const auto a = losses(one), b = losses(two);
  REQUIRE(b.size() == a.size());
  for (size_t i = 0; i < a.size(); ++i) CHECK(b[i] == Approx(a[i]).epsilon(2e-3));
  fs::remove_all(two);
}

TEST_CASE("resume works with another world size and continues the same run", "[e2e][distributed]") {
  const std::string one = reference_run();
  const std::string wd = flexmap::testing::temp_dir("dist_resume");
  // 2 ranks x 2 to step 3, then 1 process x 4 to step 5: the same steps as the reference's.
  auto r = run(app("flexmap_train") + " --nproc 2 " + train_args(wd, 3, kSmooth), wd + ".log");
  INFO(r.second);
  REQUIRE(r.first == 0);
  REQUIRE(latest_step(wd) == 3);
  r = run(app("flexmap_train") + " " + train_args(wd, 5, kSmooth + " --resume", 4), wd + ".resume.log");
  INFO(r.second);
  REQUIRE(r.first == 0);
  const auto d = compare_models(model_of(one, 5), model_of(wd, 5), 1e-6);
  INFO(d.beyond << " of " << d.total << " parameters differ by more than 1e-6, the largest by " << d.largest);
  CHECK(d.largest <= 1e-6);
  fs::remove_all(wd);
}

TEST_CASE("a 2-rank evaluation equals the 1-rank one", "[e2e][distributed]") {
  const std::string one = reference_run();
  const std::string wd = flexmap::testing::temp_dir("dist_eval");
  const std::string args =
      "--config configs/smoke.yaml --set run.num_threads=1 --set eval.num_samples=7 "
      "--set eval.vis=0 --configs front,front_back --checkpoint " +
      one + "/checkpoints/iter_5 --work-dir ";
  auto a = run(app("flexmap_eval") + " " + args + wd + "/one", wd + ".one.log");
  INFO(a.second);
  REQUIRE(a.first == 0);
  auto b = run(app("flexmap_eval") + " --nproc 2 " + args + wd + "/two", wd + ".two.log");
  INFO(b.second);
  REQUIRE(b.first == 0);
  for (const std::string config : {"front", "front_back"}) {
    // Every frame in sample order, bit for bit; no frame twice.
    CHECK(read_text(wd + "/one/" + config + "/predictions.json") ==
          read_text(wd + "/two/" + config + "/predictions.json"));
    CHECK(read_text(wd + "/one/" + config + "/ground_truth.json") ==
          read_text(wd + "/two/" + config + "/ground_truth.json"));
  }
  const auto m1 = nlohmann::json::parse(read_text(wd + "/one/metrics.json")).at("configs");
  const auto m2 = nlohmann::json::parse(read_text(wd + "/two/metrics.json")).at("configs");
  CHECK(m1 == m2);
  CHECK(m1.dump().find("\"mAP\"") != std::string::npos);
  fs::remove_all(wd);
}

TEST_CASE("a killed or hung rank ends the run with the collective's error and the checkpoint stays resumable",
          "[e2e][distributed]") {
  const std::string wd = flexmap::testing::temp_dir("dist_fault");
  for (const int sig : {SIGKILL, SIGSTOP}) {
    const std::string run_dir = wd + "/run_" + std::to_string(sig);
    const flexmap::dist::StoreServer store;
    // Each rank started by hand (as torchrun would), so that nothing but the collective notices.
    const std::string args = train_args(run_dir, 1000, "--set train.max_iters=1000 --set dist.timeout_s=10");
    const pid_t r0 = spawn("env " + rank_env(0, store.port()) + app("flexmap_train") + " " + args, run_dir + ".0.log");
    const pid_t r1 = spawn("env " + rank_env(1, store.port()) + app("flexmap_train") + " " + args, run_dir + ".1.log");
    REQUIRE(wait_for_step(run_dir, 2, 180, r0));
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(r1, sig);
    const int code = wait_for(r0, 60);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string log = read_text(run_dir + ".0.log");
    INFO(log);
    CHECK(code == 1);
    CHECK_THAT(log, Catch::Contains("flexmap_train: error: rank 0/2 (local 0/2): the ") && Catch::Contains("failed") &&
                        Catch::Contains("dist.timeout_s = 10 s"));
    CHECK(took < 10 + 20);  // within the timeout (a hang), or at once (a death)
    if (sig == SIGSTOP) {
      CHECK(took >= 9);
      ::kill(r1, SIGKILL);
    }
    wait_for(r1, 30);
    // The last complete checkpoint resumes in one process.
    const int64_t last = latest_step(run_dir);
    REQUIRE(last >= 2);
    check_resumes_one_step(run_dir, last, "", 4);
  }
  fs::remove_all(wd);
}

TEST_CASE("SIGTERM to the launcher stops every rank at the same step with a checkpoint", "[e2e][distributed]") {
  const std::string wd = flexmap::testing::temp_dir("dist_sigterm");
  const pid_t launcher =
      spawn(app("flexmap_train") + " --nproc 2 " + train_args(wd, 1000, "--set train.max_iters=1000"), wd + ".log");
  REQUIRE(wait_for_step(wd, 2, 180, launcher));
  ::kill(launcher, SIGTERM);
  const int code = wait_for(launcher, 60);
  const std::string log = read_text(wd + ".log");
  INFO(log);
  CHECK(code == 128 + SIGTERM);
  CHECK_THAT(log, Catch::Contains("stopped by SIGTERM at step"));
  const int64_t stopped = latest_step(wd);
  CHECK(!fs::exists(wd + "/checkpoints/iter_" + std::to_string(stopped) + ".tmp"));
  // Resumable on 2 ranks.
  check_resumes_one_step(wd, stopped, "--nproc 2 ", 2);
  fs::remove_all(wd);
}

TEST_CASE("torchrun --no_python launches flexmap_train", "[e2e][distributed]") {
  // Debian's python3-torch provides `python3 -m torch.distributed.run` (torchrun).
  std::string python;
  for (const std::string candidate : {"/usr/bin/python3", "python3"}) {
    if (std::system((candidate + " -c 'import torch.distributed.run' > /dev/null 2>&1").c_str()) == 0) {
      python = candidate;
      break;
    }
  }
  if (python.empty()) {
    WARN("skipped: no python3 with torch (Debian: apt install python3-torch) to run torchrun");
    return;
  }
  // torchrun's rendezvous creates its store through Python's TCPStore, which from PyTorch 2.14 asks
  // for the libuv server whatever USE_LIBUV says; a PyTorch built without libuv (Debian's 2.14)
  // then has no working torchrun at all. Only that refusal skips; any other failure of the probe
  // is left to the launch below to report.
  const std::string probe_dir = flexmap::testing::temp_dir("dist_torchrun_probe");
  const std::string probe_log = probe_dir + "/probe.log";
  const int probe = std::system(("env USE_LIBUV=0 " + python +
                                 " -c 'import datetime, torch.distributed as d; "
                                 "d.TCPStore(\"127.0.0.1\", 0, 1, True, datetime.timedelta(seconds=10))' > " +
                                 probe_log + " 2>&1")
                                    .c_str());
  const bool no_libuv = probe != 0 && read_text(probe_log).find("without libuv support") != std::string::npos;
  fs::remove_all(probe_dir);
  if (no_libuv) {
    WARN(
        "skipped: this python3-torch's TCPStore asks for libuv even under USE_LIBUV=0 and PyTorch "
        "was built without it, so its torchrun cannot start (docs/distributed.md)");
    return;
  }
  const std::string one = reference_run();
  const std::string wd = flexmap::testing::temp_dir("dist_torchrun");
  // --redirects / --tee 1: Debian's torch 1.13 on Python 3.11 cannot parse their default "0"
  // (AttributeError in elastic/multiprocessing/api.py: Python 3.11 no longer iterates the
  // IntFlag's zero member). USE_LIBUV=0: torchrun of 2.4 and later asks for the libuv store, which
  // Debian's 2.6 and 2.14 are built without (DistStoreError); the classic store is the same protocol.
  const auto r = run(
      "env USE_LIBUV=0 " + python + " -m torch.distributed.run --standalone --nproc_per_node 2 --redirects 1 --tee 1 " +
          "--log_dir " + wd + "/torchrun_logs --no_python " + app("flexmap_train") + " " + train_args(wd, 5, kSmooth),
      wd + ".log");
  INFO(r.second);
  REQUIRE(r.first == 0);
  CHECK(compare_models(model_of(one, 5), model_of(wd, 5), 1e-6).largest <= 1e-6);
  fs::remove_all(wd);
}
