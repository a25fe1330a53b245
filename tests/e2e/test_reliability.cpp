// flexmap_train under faults (docs/reliability.md): one run per work dir, SIGTERM / SIGINT ending
// a run with a checkpoint at the next step boundary, SIGKILL at random moments (also while a
// checkpoint is written) with --resume reaching the uninterrupted run's parameters, and a full
// disk (a file-size limit) leaving the previous checkpoint intact.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>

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

// The smoke recipe, shortened: a small world, a checkpoint every step, no evaluation.
std::string train_args(const std::string& wd, int64_t max_iters) {
  return "--config configs/smoke.yaml --set data.synthetic.num_train_samples=40 --set "
         "data.synthetic.frames_per_scene=5 "
         "--set train.max_iters=" +
         std::to_string(max_iters) +
         " --set train.checkpoint_interval=1 --set train.log_interval=1 --no-eval --work-dir " + wd;
}

std::string app(const std::string& name) { return std::string(FLEXMAP_APP_DIR) + "/" + name; }

}  // namespace

TEST_CASE("one run per work dir, and SIGTERM or SIGINT end a run with a checkpoint that --resume continues",
          "[e2e][reliability]") {
  const std::string wd = flexmap::testing::temp_dir("reliability_signals");
  const std::string run_dir = wd + "/run";
  const pid_t first = spawn(app("flexmap_train") + " " + train_args(run_dir, 1000), wd + "/first.log");
  REQUIRE(wait_for_step(run_dir, 1, 120, first));
  // A second run on the same work dir stops at once, naming the first.
  const auto second = run(app("flexmap_train") + " " + train_args(run_dir, 1000), wd + "/second.log", 60);
  INFO(second.second);
  CHECK(second.first == 1);
  CHECK_THAT(second.second, Catch::Contains("in use by another run (pid " + std::to_string(first)) &&
                                Catch::Contains("app flexmap_train"));
  // SIGTERM: the current step ends, a checkpoint of it is written, exit 128 + 15.
  ::kill(first, SIGTERM);
  const int code = wait_for(first, 60);
  const std::string log = read_text(wd + "/first.log");
  INFO(log);
  CHECK(code == 128 + SIGTERM);
  CHECK_THAT(log, Catch::Contains("stopped by SIGTERM at step"));
  const int64_t stopped = latest_step(run_dir);
  REQUIRE(stopped >= 1);
  CHECK(!fs::exists(run_dir + "/checkpoints/iter_" + std::to_string(stopped) + ".tmp"));
  // --resume continues from it (and the lock of the ended run is free again).
  const auto resumed =
      run(app("flexmap_train") + " " + train_args(run_dir, stopped + 2) + " --resume", wd + "/resume.log");
  INFO(resumed.second);
  CHECK(resumed.first == 0);
  CHECK_THAT(resumed.second, Catch::Contains("at step " + std::to_string(stopped)));
  CHECK(latest_step(run_dir) == stopped + 2);
  // SIGINT, as Ctrl-C sends it, works the same.
  const pid_t third = spawn(app("flexmap_train") + " " + train_args(run_dir, 1000) + " --resume", wd + "/third.log");
  REQUIRE(wait_for_step(run_dir, stopped + 3, 120, third));
  ::kill(third, SIGINT);
  CHECK(wait_for(third, 60) == 128 + SIGINT);
  CHECK_THAT(read_text(wd + "/third.log"), Catch::Contains("stopped by SIGINT"));
  fs::remove_all(wd);
}

TEST_CASE("a full disk stops training with a clear error and leaves the previous checkpoint intact",
          "[e2e][reliability]") {
  const std::string wd = flexmap::testing::temp_dir("reliability_disk");
  const std::string run_dir = wd + "/run";
  const auto first = run(app("flexmap_train") + " " + train_args(run_dir, 2), wd + "/first.log");
  INFO(first.second);
  REQUIRE(first.first == 0);
  REQUIRE(latest_step(run_dir) == 2);
  const std::string model = run_dir + "/checkpoints/iter_2/model.pt";
  const std::string before = read_text(model);
  REQUIRE(before.size() > 400 * 1024);
  // Files may not grow past 256 KB (bash's ulimit -f counts KB; SIGXFSZ ignored, so writes fail
  // with EFBIG, as on a full disk): the checkpoint of step 3 cannot be written.
  const auto full = run("/bin/bash -c \"trap '' XFSZ; ulimit -f 256; exec " + app("flexmap_train") + " " +
                            train_args(run_dir, 4) + " --resume\"",
                        wd + "/full.log");
  INFO(full.second);
  CHECK(full.first == 1);
  CHECK_THAT(full.second, Catch::Contains("disk full"));
  CHECK(latest_step(run_dir) == 2);
  CHECK(read_text(model) == before);
  CHECK(!fs::exists(run_dir + "/checkpoints/iter_3"));
  CHECK(!fs::exists(run_dir + "/checkpoints/iter_3.tmp"));
  // With room again, --resume continues from step 2.
  const auto again = run(app("flexmap_train") + " " + train_args(run_dir, 4) + " --resume", wd + "/again.log");
  INFO(again.second);
  CHECK(again.first == 0);
  CHECK(latest_step(run_dir) == 4);
  fs::remove_all(wd);
}

TEST_CASE("flexmap_train killed at random moments resumes to the uninterrupted run's parameters",
          "[e2e][reliability][slow]") {
  const std::string wd = flexmap::testing::temp_dir("reliability_kill");
  const int64_t steps = 16;
  const auto reference = run(app("flexmap_train") + " " + train_args(wd + "/reference", steps), wd + "/reference.log");
  INFO(reference.second);
  REQUIRE(reference.first == 0);
  const std::string final_model = "/checkpoints/iter_" + std::to_string(steps) + "/model.pt";
  const std::string expected = read_text(wd + "/reference" + final_model);
  REQUIRE(!expected.empty());
  const std::string run_dir = wd + "/killed";
  std::mt19937_64 rng(20261217);
  int kills = 0, during_write = 0, finished = -1;
  for (int attempt = 0; attempt < 40 && finished != 0; ++attempt) {
    const bool resume = latest_step(run_dir) >= 0;
    const pid_t pid = spawn(app("flexmap_train") + " " + train_args(run_dir, steps) + (resume ? " --resume" : ""),
                            wd + "/attempt_" + std::to_string(attempt) + ".log");
    // A random moment: startup, a step, or a checkpoint being written.
    const double delay = std::uniform_real_distribution<double>(0.5, 3.5)(rng);
    finished = wait_for(pid, delay);
    if (finished >= 0) {  // it ended by itself
      INFO(read_text(wd + "/attempt_" + std::to_string(attempt) + ".log"));
      REQUIRE(finished == 0);
      break;
    }
    ::kill(pid, SIGKILL);
    REQUIRE(wait_for(pid, 30) == 128 + SIGKILL);
    ++kills;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run_dir + "/checkpoints", ec)) {
      if (e.path().extension() == ".tmp") ++during_write;
    }
  }
  WARN("SIGKILL " << kills << " times (" << during_write << " while a checkpoint was being written) before the run "
                  << "finished");
  REQUIRE(finished == 0);
  CHECK(kills >= 5);
  CHECK(latest_step(run_dir) == steps);
  // Exact resume: the same parameters, byte for byte.
  CHECK(read_text(run_dir + final_model) == expected);
  fs::remove_all(wd);
}
