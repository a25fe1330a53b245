// flexmap_prepare: checks a dataset copy and prepares it for training and evaluation
// (docs/datasets.md), for every dataset of the registry that needs it (nuScenes, Argoverse 2): a
// preflight that lists every problem found, then the GT cache of each split, then the val split's
// ground_truth.json in the result-file format (camera metadata and ego poses included), against
// which an external BEV method's ego-frame predictions are scored with `flexmap_eval --predictions
// P --ground-truth G` (the paper's baseline protocol).
#include <cstdio>
#include <filesystem>
#include <functional>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/data/registry/dataset_registry.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/experiment/app.h"
#include "flexmap/inference/predict.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
namespace fs = std::filesystem;

// The val split's GT of every configured camera at the evaluation's point count, as a result
// file; `image(i, v)` is the image file of view v of sample i.
void write_ground_truth(const data::Dataset& dataset, const std::function<std::string(int64_t, size_t)>& image,
                        const std::string& path) {
  evaluation::ResultFile file;
  file.meta.bev_range = dataset.options().gt().bev_range();
  const std::string folder = fs::path(path).parent_path().string();
  ProgressSettings po;
  po.unit = "samples";
  Progress progress("ground_truth.json", dataset.size(), po);
  for (int64_t i = 0; i < dataset.size(); ++i) {
    data::SampleRequest request;
    request.with_images = false;
    request.num_points = dataset.options().gt().eval_num_points();
    const data::Sample sample = dataset.sample(i, request);
    for (size_t v = 0; v < sample.views.size(); ++v) {
      evaluation::ResultFrame frame = inference::ground_truth_frame(sample, sample.views[v]);
      frame.image = fs::relative(fs::absolute(image(i, v)), fs::absolute(folder)).generic_string();
      file.frames.push_back(std::move(frame));
    }
    progress.advance();
  }
  progress.finish();
  evaluation::write_result_file(path, file, evaluation::FileKind::kGroundTruth);
}

}  // namespace

int main(int argc, char** argv) {
  AppSpec spec{"flexmap_prepare",
               "Check a nuScenes or Argoverse 2 copy (every problem is listed), build its GT caches and write the "
               "val split's ground_truth.json (docs/datasets.md).",
               /*uses_config=*/true,
               {}};
  spec.options = {{"skip-ground-truth", "", "do not write the val split's ground_truth.json", false}};
  return run_app(spec, argc, argv, [](AppContext& ctx) {
    const auto& options = ctx.config->options.data();
    // load_experiment_config checked the name against the registry
    const data::DatasetEntry& entry = *data::find_dataset(options.dataset());
    if (!entry.prepare) {
      throw config_error("", "data.dataset",
                         "'" + options.dataset() + "' needs no preparation (it is made on the fly)");
    }
    const std::shared_ptr<const data::Dataset> val = entry.prepare(options);
    const auto image = [&](int64_t i, size_t v) { return entry.image_path(*val, i, v); };
    const std::string cache_folder = entry.cache_folder(options), val_split = entry.val_split(options);
    if (!ctx.cli.flag("skip-ground-truth")) {
      const std::string path = cache_folder + "/ground_truth_" + val_split + ".json";
      write_ground_truth(*val, image, path);
      spdlog::info("wrote {}", path);
      std::printf("%s\n", path.c_str());
    }
    return 0;
  });
}
