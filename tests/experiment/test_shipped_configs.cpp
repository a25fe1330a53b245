// Every YAML file under configs/ must load and validate, so a broken shipped config fails CI.
// Top-level files are whole experiments; files under configs/_base_/ are fragments, validated with
// a run name supplied (the one required key a fragment does not set).
#include <filesystem>

#include "flexmap/core/error.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/model/vggt/aggregator_options.h"
#include "flexmap/training/trainer.h"
#include "support/catch.h"

namespace fs = std::filesystem;

TEST_CASE("every shipped config loads and validates", "[core][config]") {
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator("configs")) {
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 10);
  for (const auto& file : files) {
    const bool fragment = file.find("_base_") != std::string::npos;
    INFO(file);
    CHECK_NOTHROW(flexmap::experiment::load_experiment_config(
        file, fragment ? std::vector<std::string>{"run.name=fragment_check"} : std::vector<std::string>{}));
  }
}

TEST_CASE("training a frozen geometry transformer without weights is a config error unless random weights are meant",
          "[core][config]") {
  using flexmap::model::vggt::check_pretrained_weights;
  const auto paper =
      flexmap::experiment::load_experiment_config("configs/flexmap_nuscenes.yaml").options.model().geometry();
  try {
    check_pretrained_weights(paper);
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK(e.kind() == flexmap::ErrorKind::kConfig);
    CHECK_THAT(e.what(), Catch::Contains("model.geometry.checkpoint") && Catch::Contains("random_weights"));
  }
  CHECK_NOTHROW(check_pretrained_weights(flexmap::experiment::load_experiment_config(
                                             "configs/flexmap_nuscenes.yaml", {"model.geometry.random_weights=true"})
                                             .options.model()
                                             .geometry()));
  CHECK_NOTHROW(check_pretrained_weights(
      flexmap::experiment::load_experiment_config("configs/flexmap_nuscenes.yaml", {"model.geometry.checkpoint=x.pt"})
          .options.model()
          .geometry()));
  // The trainer checks it before it builds anything (a 909 M-parameter VGGT would take seconds).
  CHECK_THROWS_WITH(
      flexmap::training::Trainer(
          trainer_options(flexmap::experiment::load_experiment_config("configs/flexmap_nuscenes.yaml").options), "",
          ""),
      Catch::Contains("model.geometry.checkpoint"));
  // The tiny preset says so (configs/_base_/geometry/vggt_tiny.yaml), also where smoke.yaml freezes it.
  const auto smoke = flexmap::experiment::load_experiment_config("configs/smoke.yaml").options.model().geometry();
  CHECK(smoke.frozen());
  CHECK(smoke.random_weights());
  CHECK_NOTHROW(check_pretrained_weights(smoke));
}

TEST_CASE("the geometry presets have the official and the tiny sizes", "[core][config]") {
  const auto big = flexmap::experiment::load_experiment_config("configs/flexmap_nuscenes.yaml").options.model();
  CHECK(big.geometry().embed_dim() == 1024);
  CHECK(big.geometry().depth() == 24);
  CHECK(big.geometry().num_heads() == 16);
  CHECK(big.geometry().num_register_tokens() == 4);
  CHECK(big.geometry().patch_embed().depth() == 24);
  CHECK(big.geometry().out_layers() == std::vector<int64_t>{4, 11, 17, 23});
  CHECK(big.geometry().frozen());
  CHECK(big.fusion().features() == 256);
  CHECK(big.enhancer().num_layers() == 4);
  CHECK(big.enhancer().window() == 5);
  CHECK(big.decoder().num_layers() == 6);
  CHECK(big.decoder().num_instances() == 50);
  CHECK(big.decoder().num_points() == 20);
  CHECK(big.decoder().num_heads() == 8);
  CHECK(big.decoder().num_sampling_points() == 4);
  const auto av2 =
      flexmap::experiment::load_experiment_config("configs/flexmap_av2.yaml", {"model.geometry.checkpoint=model.pt"})
          .options.data();
  CHECK(av2.camera_configs().size() == 3);
  CHECK(av2.camera_configs().at("full").size() == 7);
}
