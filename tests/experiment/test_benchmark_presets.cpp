#include "flexmap/experiment/benchmark_presets.h"

#include "flexmap/core/error.h"
#include "flexmap/experiment/experiment_config.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::experiment;

namespace {

// data.image_size as a shipped config states it.
std::vector<int64_t> config_image_size(const std::string& file) {
  return load_experiment_config(testing::project_dir() + "/" + file, {"run.name=t"}).options.data().image_size();
}

}  // namespace

TEST_CASE("the benchmark presets are the shipped configs' models and image sizes", "[experiment][bench]") {
  // The presets read paths relative to the repository root, where the tests run.
  CHECK(preset_image_size("paper") == config_image_size("configs/_base_/data/nuscenes.yaml"));
  CHECK(preset_image_size("paper") == std::vector<int64_t>{294, 518});
  CHECK(preset_image_size("tiny") == config_image_size("configs/_base_/data/synthetic.yaml"));
  CHECK(preset_image_size("smoke") == config_image_size("configs/smoke.yaml"));
  const auto paper = benchmark_preset("paper");
  CHECK(paper.model_config == "configs/_base_/model/flexmap_paper.yaml");
  CHECK(paper.options.model().geometry().embed_dim() == 1024);  // VGGT-1B
  CHECK(paper.options.model().geometry().random_weights());
  CHECK(paper.image_size == std::vector<int64_t>{294, 518});
  const auto tiny = benchmark_preset("tiny");
  CHECK(tiny.options.model().geometry().embed_dim() == 64);
  CHECK(tiny.image_size == config_image_size("configs/_base_/data/synthetic.yaml"));
  CHECK_THROWS_WITH(benchmark_preset("huge"), "unknown preset 'huge' (tiny, paper)");
  CHECK_THROWS_WITH(preset_image_size("huge"), "unknown image size preset 'huge' (tiny, paper, smoke)");
}
