#include "flexmap/experiment/benchmark_presets.h"

#include "flexmap/core/error.h"
#include "flexmap/experiment/experiment_config.h"

namespace flexmap::experiment {

std::vector<int64_t> preset_image_size(const std::string& name) {
  const std::string file = name == "paper"   ? "configs/_base_/data/nuscenes.yaml"
                           : name == "tiny"  ? "configs/_base_/data/synthetic.yaml"
                           : name == "smoke" ? "configs/smoke.yaml"
                                             : "";
  if (file.empty()) throw usage_error("unknown image size preset '" + name + "' (tiny, paper, smoke)");
  return load_experiment_config(file, {"run.name=bench"}).options.data().image_size();
}

BenchmarkPreset benchmark_preset(const std::string& name) {
  if (name != "tiny" && name != "paper") throw usage_error("unknown preset '" + name + "' (tiny, paper)");
  BenchmarkPreset p;
  p.model_config = "configs/_base_/model/flexmap_" + name + ".yaml";
  p.options = load_experiment_config(p.model_config, {"run.name=bench", "model.geometry.random_weights=true"}).options;
  p.image_size = preset_image_size(name);
  return p;
}

}  // namespace flexmap::experiment
