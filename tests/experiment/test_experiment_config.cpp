#include <fstream>
#include "flexmap/core/config_reader.h"
#include "flexmap/experiment/experiment_config.h"

#include "support/catch.h"
#include "support/fixtures.h"

using flexmap::experiment::load_experiment_config;

TEST_CASE("the smoke config resolves through its base chain", "[core][config]") {
  const auto cfg = load_experiment_config("configs/smoke.yaml");
  const auto& o = cfg.options;
  CHECK(o.run().name() == "smoke");
  CHECK(o.model().geometry().embed_dim() == 64);   // vggt_tiny over vggt_1b
  CHECK(o.model().geometry().patch_size() == 14);  // from vggt_1b
  CHECK(o.model().fusion().features() == 64);      // flexmap_tiny over flexmap_paper
  CHECK(o.model().decoder().num_points() == 20);   // flexmap_paper
  CHECK(o.train().max_iters() == 3200);            // smoke over train/paper
  CHECK(o.model().geometry().frozen());            // smoke over vggt_tiny (trained there)
  CHECK(cfg.tree.source_of("model.geometry.frozen") == "configs/smoke.yaml");
  CHECK(o.train().optimizer().weight_decay() == Approx(0.01).margin(0));
  CHECK(o.data().camera_configs().at("all6").size() == 6);
  CHECK(cfg.tree.source_of("train.max_iters") == "configs/smoke.yaml");
  // 200 held-out samples, one in 10 of 50 val scenes of 40 frames.
  CHECK(o.data().synthetic().num_val_samples() == 2000);
  CHECK(o.eval().sample_stride() == 10);
  CHECK(cfg.tree.source_of("model.geometry.embed_dim") == "configs/_base_/geometry/vggt_tiny.yaml");
}

TEST_CASE("overrides reach nested sections of the experiment", "[core][config]") {
  const auto cfg = load_experiment_config(
      "configs/smoke.yaml", {"model.decoder.num_layers=2", "train.bf16=true", "model.geometry.out_layers=[1,3]",
                             "model.fusion.out_channels=[32,64]"});
  CHECK(cfg.options.model().decoder().num_layers() == 2);
  CHECK(cfg.options.train().bf16());
  CHECK(cfg.options.model().geometry().out_layers() == std::vector<int64_t>{1, 3});
  CHECK(cfg.options.model().fusion().out_channels() == std::vector<int64_t>{32, 64});
}

TEST_CASE("cross-section checks name the offending key", "[core][config]") {
  // out_layers and fusion.out_channels must stay in step.
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"model.geometry.out_layers=[1,3]"}),
                    "configs/_base_/model/flexmap_tiny.yaml: model.fusion.out_channels: needs one entry per "
                    "geometry.out_layers entry");
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml",
                                           {"train.camera_configs=[front,nope]", "train.camera_config_weights=null"}),
                    "--set train.camera_configs=[front,nope]: train.camera_configs: 'nope' is not defined under "
                    "data.camera_configs");
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"train.camera_config_weights={nope: 2}"}),
                    Catch::Contains("train.camera_config_weights: 'nope' is not in train.camera_configs"));
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"train.camera_config_weights=[1,2]"}),
                    Catch::Contains("train.camera_config_weights"));
  CHECK(load_experiment_config("configs/smoke.yaml").options.train().camera_config_weights() ==
        flexmap::training::ConfigWeights{{"all6", 6.0}});
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"model.decoder.num_points=10"}),
                    Catch::Contains("data.gt.num_points: is 20 but model.decoder.num_points is 10"));
  CHECK_THROWS_WITH(
      load_experiment_config("configs/smoke.yaml", {"model.fusion.at_output_size=half"}),
      Catch::Contains("model.fusion.at_output_size: must be one of none, conv, refine, fuse (got 'half')"));
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"run.device=cuda:x"}),
                    Catch::Contains("run.device: must be one of cpu, cuda, cuda:N (got 'cuda:x')"));
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"data.dataset=kitti"}),
                    Catch::Contains("data.dataset: must be one of synthetic, nuscenes, av2 (got 'kitti')"));
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"eval.sample_stride=0"}),
                    "--set eval.sample_stride=0: eval.sample_stride: must be >= 1");
  CHECK_THROWS_WITH(load_experiment_config("configs/smoke.yaml", {"model.decoder.num_layer=2"}),
                    "--set model.decoder.num_layer=2: model.decoder.num_layer: unknown key (did you mean num_layers?)");
}

TEST_CASE("the resolved config loads back to the same options", "[core][config]") {
  const auto cfg = load_experiment_config("configs/smoke.yaml", {"train.optimizer.lr=3e-4"});
  const std::string dir = flexmap::testing::temp_dir("resolved");
  const std::string path = dir + "/config.yaml";
  std::ofstream(path) << flexmap::experiment::resolved_config_yaml(cfg.options);
  const auto back = load_experiment_config(path);
  CHECK(flexmap::experiment::resolved_config_yaml(back.options) ==
        flexmap::experiment::resolved_config_yaml(cfg.options));
  CHECK(back.options.train().optimizer().lr() == Approx(3e-4).epsilon(1e-12));
}

TEST_CASE("work dir comes from the command line then run.work_dir then the run name", "[core][config]") {
  auto cfg = load_experiment_config("configs/smoke.yaml");
  CHECK(flexmap::experiment::resolve_work_dir(cfg.options, std::nullopt) == "work_dirs/smoke");
  CHECK(flexmap::experiment::resolve_work_dir(cfg.options, std::string("/tmp/x")) == "/tmp/x");
  cfg = load_experiment_config("configs/smoke.yaml", {"run.work_dir=/data/run1"});
  CHECK(flexmap::experiment::resolve_work_dir(cfg.options, std::nullopt) == "/data/run1");
}
