#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"
#include "flexmap/training/checkpoint.h"
#include "flexmap/training/lr_schedule.h"
#include "flexmap/training/train_hooks.h"
#include "flexmap/training/trainer.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/train_test_support.h"

using namespace flexmap;
using namespace flexmap::training;
namespace fs = std::filesystem;

TEST_CASE("resume continues exactly where an uninterrupted run would be", "[training][trainer]") {
  const auto options = testing::small_experiment(4);  // decoder dropout 0.1: the RNG state matters
  const std::string full_dir = testing::temp_dir("trainer_full"), split_dir = testing::temp_dir("trainer_split");
  Trainer full(trainer_options(options), full_dir, "");
  full.run();
  REQUIRE(full.history().size() == 4);
  {
    Trainer first(trainer_options(options), split_dir, "");
    first.run(2);  // stops after step 2 (a checkpoint)
    REQUIRE(first.step() == 2);
    for (int i = 0; i < 2; ++i) CHECK(first.history()[i].loss == Approx(full.history()[i].loss).margin(1e-6));
  }
  Trainer second(trainer_options(options), split_dir, "");
  REQUIRE(second.resume());
  CHECK(second.step() == 2);
  second.run();
  REQUIRE(second.history().size() == 2);
  for (int i = 0; i < 2; ++i) {
    INFO("step " << i + 3);
    CHECK(second.history()[i].step == full.history()[i + 2].step);
    CHECK(std::abs(second.history()[i].loss - full.history()[i + 2].loss) <= 1e-6);
    CHECK(second.history()[i].lr == Approx(full.history()[i + 2].lr).epsilon(1e-12));
  }
  // The logs of every step and the checkpoints are on disk.
  CHECK(fs::exists(split_dir + "/checkpoints/iter_2/optimizer.pt"));
  CHECK(*latest_checkpoint(split_dir + "/checkpoints") == split_dir + "/checkpoints/iter_4");
}

TEST_CASE("every logged step has finite named terms per decoder layer, in the record and the log",
          "[training][trainer]") {
  const auto options = testing::small_experiment(3);
  const std::string dir = testing::temp_dir("trainer_log");
  Trainer t(trainer_options(options), dir, "");
  t.run();
  const std::vector<std::string> names = {"cls", "d0.cls", "d0.dir", "d0.pts", "dir", "pts", "pv_seg"};
  REQUIRE(t.history().size() == 3);
  for (const auto& r : t.history()) {
    CHECK(std::isfinite(r.loss));
    std::vector<std::string> got;
    for (const auto& [name, value] : r.terms) {
      got.push_back(name);
      CHECK(std::isfinite(value));
    }
    CHECK(got == names);  // 2 decoder layers (small_experiment) and the smoke config's pv_seg
    CHECK(r.grad_norm > 0);
    CHECK(r.frames == 4);
    CHECK(r.peak_rss_gib > 0);
    CHECK(r.phases.forward.total() > 0);
    CHECK(r.phases.backward > 0);
  }
  std::ifstream log(dir + "/train_log.jsonl");
  std::string line;
  for (size_t i = 0; std::getline(log, line); ++i) {
    REQUIRE(i < 3);
    const auto j = nlohmann::json::parse(line);
    CHECK(j.at("step") == static_cast<int64_t>(i + 1));
    CHECK(j.at("loss").get<double>() == t.history()[i].loss);
    CHECK(j.at("terms").get<std::map<std::string, double>>() == t.history()[i].terms);
  }
}

TEST_CASE("hooks run in order around the steps, the eval hook at eval_interval and at the end", "[training][trainer]") {
  auto options = testing::small_experiment(4);
  options.train().eval_interval(3).checkpoint_interval(0);
  const std::string dir = testing::temp_dir("trainer_hooks");
  Trainer t(trainer_options(options), dir, "");
  struct Counter : TrainerHook {
    std::vector<std::string> calls;
    void before_train(Trainer&, int64_t last) override { calls.push_back("before " + std::to_string(last)); }
    void before_step(Trainer& tr, int64_t step) override {
      calls.push_back("pre " + std::to_string(step) + "/" + std::to_string(tr.step()));
    }
    void after_step(Trainer& tr, const StepRecord& r) override {
      calls.push_back("step " + std::to_string(r.step) + "/" + std::to_string(tr.step()));
    }
    void after_train(Trainer&) override { calls.push_back("after"); }
  };
  auto counter = std::make_shared<Counter>();
  t.register_hook(counter);
  std::vector<std::pair<int64_t, std::string>> evals;
  t.register_hook(
      std::make_shared<EvalHook>([&](int64_t step, const std::string& folder) { evals.emplace_back(step, folder); }));
  const auto folder = t.run();
  CHECK(counter->calls == std::vector<std::string>{"before 4", "pre 1/0", "step 1/1", "pre 2/1", "step 2/2", "pre 3/2",
                                                   "step 3/3", "pre 4/3", "step 4/4", "after"});
  REQUIRE(evals.size() == 2);
  CHECK(evals[0] == std::make_pair(int64_t{3}, dir + "/checkpoints/iter_3"));  // written for the evaluation
  CHECK(evals[1] == std::make_pair(int64_t{4}, dir + "/checkpoints/iter_4"));  // the final checkpoint
  CHECK(folder == dir + "/checkpoints/iter_4");
  CHECK(t.checkpoint() == folder);  // once per step
}

TEST_CASE("a hook's state is saved with each checkpoint and handed back on resume", "[training][trainer]") {
  auto options = testing::small_experiment(3);
  options.train().checkpoint_interval(1);
  const std::string dir = testing::temp_dir("trainer_hook_state");
  // Counts the steps it has seen, over resumes.
  struct Steps : TrainerHook {
    double seen = 0;
    void after_step(Trainer&, const StepRecord&) override { ++seen; }
    std::string state_key() const override { return "steps_seen"; }
    HookState state() const override { return {{"seen", seen}}; }
    void load_state(const HookState& s) override { seen = s.at("seen"); }
  };
  {
    Trainer t(trainer_options(options), dir, "");
    t.register_hook(std::make_shared<Steps>());
    t.run(2);
  }
  // The checkpoint hook runs last: the checkpoint of step 2 holds the state after step 2.
  const auto j = nlohmann::json::parse(std::ifstream(dir + "/checkpoints/iter_2/state.json"));
  CHECK(j.at("hooks").at("steps_seen").at("seen").get<double>() == 2);
  const double base_lr = j.at("hooks").at("lr_schedule").at("base_lr").get<double>();
  CHECK(base_lr == Approx(options.train().optimizer().lr()).epsilon(1e-12));
  {
    Trainer resumed(trainer_options(options), dir, "");
    REQUIRE(resumed.resume());
    auto steps = std::make_shared<Steps>();
    resumed.register_hook(steps);  // after resume(): restored on registration
    CHECK(steps->seen == 2);
    resumed.run();
    CHECK(steps->seen == 3);
  }
  // A checkpoint from before the schedule was a hook (base_lr at the top level) resumes with it.
  auto old = nlohmann::json::parse(std::ifstream(dir + "/checkpoints/iter_2/state.json"));
  old.erase("hooks");
  old["base_lr"] = 4 * base_lr;
  std::ofstream(dir + "/checkpoints/iter_2/state.json") << old.dump();
  std::ofstream(dir + "/checkpoints/latest") << "iter_2\n";
  {
    Trainer from_old(trainer_options(options), dir, "");
    REQUIRE(from_old.resume());
    from_old.run();
    REQUIRE(from_old.history().size() == 1);
    const auto& o = options.train().optimizer();
    CHECK(from_old.history()[0].lr == Approx(learning_rate(o, 2, 3, 4 * base_lr)).epsilon(1e-12));
  }
  // A state the hook rejects names the file.
  old["hooks"] = {{"lr_schedule", {{"base_lr", -1.0}}}};
  std::ofstream(dir + "/checkpoints/iter_2/state.json") << old.dump();
  std::ofstream(dir + "/checkpoints/latest") << "iter_2\n";
  Trainer bad(trainer_options(options), dir, "");
  CHECK_THROWS_WITH(bad.resume(), Catch::Contains("iter_2/state.json") && Catch::Contains("hooks.lr_schedule") &&
                                      Catch::Contains("base_lr"));
}

TEST_CASE("non-finite losses skip the step and abort after max_non_finite in a row", "[training][trainer]") {
  auto options = testing::small_experiment(10);
  options.train().optimizer().lr(1e30).warmup_iters(0).grad_clip(0);  // the first update blows the weights up
  options.train().max_non_finite(2);
  options.train().checkpoint_interval(0);
  Trainer t(trainer_options(options), testing::temp_dir("trainer_nan"), "");
  try {
    t.run();
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("non-finite"));
  }
  REQUIRE(t.history().size() >= 2);  // a finite first step, then skipped ones until the abort
  CHECK(t.history().back().skipped);
}

TEST_CASE("checkpoint problems are clear errors", "[training][trainer]") {
  const auto options = testing::small_experiment(2);
  const std::string dir = testing::temp_dir("trainer_ckpt");
  {
    Trainer t(trainer_options(options), dir, "");
    t.run();
  }
  const std::string model = dir + "/checkpoints/iter_2/model.pt";
  fs::resize_file(model, fs::file_size(model) / 2);  // truncated
  Trainer again(trainer_options(options), dir, "");
  try {
    again.resume();
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("model.pt"));
  }
  // `latest` naming a missing folder.
  std::ofstream(dir + "/checkpoints/latest") << "iter_99\n";
  CHECK_THROWS_AS(latest_checkpoint(dir + "/checkpoints"), flexmap::Error);
}

TEST_CASE("load-from reports missing and unexpected keys", "[training][trainer]") {
  auto options = testing::small_experiment(2);
  const std::string dir = testing::temp_dir("trainer_load");
  options.model().enhancer().enabled(false);
  {
    Trainer t(trainer_options(options), dir, "");
    t.run();
  }
  auto with_enhancer = testing::small_experiment(2);
  Trainer t(trainer_options(with_enhancer), testing::temp_dir("trainer_load2"), "");
  const auto report = load_weights(dir + "/checkpoints/iter_2", *t.model());
  CHECK(!report.missing.empty());
  CHECK(report.missing.front().rfind("enhancer.", 0) == 0);
  CHECK(report.unexpected.empty());
  CHECK(report.loaded > 0);
}
