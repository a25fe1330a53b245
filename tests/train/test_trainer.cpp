#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "flexmap/core/error.h"
#include "flexmap/train/checkpoint.h"
#include "flexmap/train/trainer.h"
#include "support/fixtures.h"
#include "train_test_support.h"

using namespace flexmap;
using namespace flexmap::train;
namespace fs = std::filesystem;

TEST_CASE("resume continues exactly where an uninterrupted run would be", "[train][trainer]") {
  const auto options = testing::small_experiment(4);  // decoder dropout 0.1: the RNG state matters
  const std::string full_dir = testing::temp_dir("trainer_full"), split_dir = testing::temp_dir("trainer_split");
  Trainer full(options, full_dir, "");
  full.run();
  REQUIRE(full.history().size() == 4);
  {
    Trainer first(options, split_dir, "");
    first.run(2);  // stops after step 2 (a checkpoint)
    REQUIRE(first.step() == 2);
    for (int i = 0; i < 2; ++i) CHECK(first.history()[i].loss == Approx(full.history()[i].loss).margin(1e-6));
  }
  Trainer second(options, split_dir, "");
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

TEST_CASE("every logged step has finite terms per decoder layer", "[train][trainer]") {
  const auto options = testing::small_experiment(3);
  Trainer t(options, testing::temp_dir("trainer_log"), "");
  t.run();
  for (const auto& r : t.history()) {
    CHECK(std::isfinite(r.loss));
    CHECK(r.cls.size() == 2);
    CHECK(r.pts.size() == 2);
    CHECK(r.dir.size() == 2);
    CHECK(r.grad_norm > 0);
    CHECK(r.frames == 4);
    CHECK(r.peak_rss_gib > 0);
  }
}

TEST_CASE("non-finite losses skip the step and abort after max_non_finite in a row", "[train][trainer]") {
  auto options = testing::small_experiment(10);
  options.train().optimizer().lr(1e30).warmup_iters(0).grad_clip(0);  // the first update blows the weights up
  options.train().max_non_finite(2);
  options.train().checkpoint_interval(0);
  Trainer t(options, testing::temp_dir("trainer_nan"), "");
  try {
    t.run();
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("non-finite"));
  }
  REQUIRE(t.history().size() >= 2);  // a finite first step, then skipped ones until the abort
  CHECK(t.history().back().skipped);
}

TEST_CASE("checkpoint problems are clear errors", "[train][trainer]") {
  const auto options = testing::small_experiment(2);
  const std::string dir = testing::temp_dir("trainer_ckpt");
  {
    Trainer t(options, dir, "");
    t.run();
  }
  const std::string model = dir + "/checkpoints/iter_2/model.pt";
  fs::resize_file(model, fs::file_size(model) / 2);  // truncated
  Trainer again(options, dir, "");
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

TEST_CASE("load-from reports missing and unexpected keys", "[train][trainer]") {
  auto options = testing::small_experiment(2);
  const std::string dir = testing::temp_dir("trainer_load");
  options.model().enhancer().enabled(false);
  {
    Trainer t(options, dir, "");
    t.run();
  }
  auto with_enhancer = testing::small_experiment(2);
  Trainer t(with_enhancer, testing::temp_dir("trainer_load2"), "");
  const auto report = load_weights(dir + "/checkpoints/iter_2", *t.model());
  CHECK(!report.missing.empty());
  CHECK(report.missing.front().rfind("enhancer.", 0) == 0);
  CHECK(report.unexpected.empty());
  CHECK(report.loaded > 0);
}
