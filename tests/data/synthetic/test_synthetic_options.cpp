#include "flexmap/core/config_reader.h"
#include "flexmap/core/config_tree.h"
#include "flexmap/core/error.h"
#include "flexmap/data/data_options.h"
#include "flexmap/experiment/experiment_config.h"
#include "support/catch.h"

using namespace flexmap;
using namespace flexmap::experiment;

TEST_CASE("the shipped synthetic config sets data.synthetic", "[data][synthetic]") {
  const auto cfg = load_experiment_config("configs/smoke.yaml");
  const auto& s = cfg.options.data().synthetic();
  CHECK(s.rig() == "nuscenes6");
  CHECK(s.frames_per_scene() >= 2);
  CHECK(cfg.options.data().image_size() == std::vector<int64_t>{84, 294});
  CHECK(s.principal_row() == Approx(0.1));  // the top crop of the smoke run
}

TEST_CASE("bad synthetic options are config errors naming the key", "[data][synthetic]") {
  auto expect_error = [](const std::string& override_text, const std::string& key) {
    try {
      load_experiment_config("configs/smoke.yaml", {override_text});
      FAIL("no error for " << override_text);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::kConfig);
      CHECK(std::string(e.what()).find(key) != std::string::npos);
    }
  };
  expect_error("data.synthetic.rig=nope", "data.synthetic.rig");
  expect_error("data.synthetic.rig=custom", "data.synthetic.cameras");
  expect_error("data.synthetic.world.max_lanes=5", "data.synthetic.world.max_lanes");
  expect_error("data.synthetic.world.curve_probability=1.5", "data.synthetic.world.curve_probability");
  expect_error("data.synthetic.photometric.noise_std=-0.1", "data.synthetic.photometric.noise_std");
  expect_error("data.synthetic.frames_per_scene=0", "data.synthetic.frames_per_scene");
}
