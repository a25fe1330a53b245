// flexmap_prepare: checks a dataset copy and prepares it for training and evaluation
// (docs/datasets.md). For nuScenes: a preflight that lists every problem found, then the GT cache
// of each split, then the val split's ground_truth.json in the result-file format (camera
// metadata and ego poses included), against which an external BEV method's ego-frame predictions
// are scored with `flexmap_eval --predictions P --ground-truth G` (the paper's baseline protocol).
#include <cstdio>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "flexmap/app/app.h"
#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/preflight.h"
#include "flexmap/eval/result_file.h"
#include "flexmap/inference/predict.h"

namespace {

using namespace flexmap;
namespace fs = std::filesystem;

// The val split's GT of every configured camera at the evaluation's point count, as a result file.
void write_ground_truth(const data::nuscenes::NuscenesDataset& dataset, const std::string& path) {
  eval::ResultFile file;
  file.meta.bev_range = dataset.options().gt().bev_range();
  const std::string folder = fs::path(path).parent_path().string();
  ProgressOptions po;
  po.unit = "samples";
  Progress progress("ground_truth.json", dataset.size(), po);
  for (int64_t i = 0; i < dataset.size(); ++i) {
    data::SampleRequest request;
    request.with_images = false;
    request.num_points = dataset.options().gt().eval_num_points();
    const data::Sample sample = dataset.sample(i, request);
    for (size_t v = 0; v < sample.views.size(); ++v) {
      eval::ResultFrame frame = inference::ground_truth_frame(sample, sample.views[v]);
      frame.image = fs::relative(fs::absolute(dataset.root() + "/" +
                                              dataset.index().samples[static_cast<size_t>(i)].cameras[v].filename),
                                 fs::absolute(folder))
                        .generic_string();
      file.frames.push_back(std::move(frame));
    }
    progress.advance();
  }
  progress.finish();
  eval::write_result_file(path, file, eval::FileKind::kGroundTruth);
}

}  // namespace

int main(int argc, char** argv) {
  AppSpec spec{"flexmap_prepare",
               "Check a dataset copy (every problem is listed), build its GT caches and write the val split's "
               "ground_truth.json (docs/datasets.md).",
               /*uses_config=*/true,
               {}};
  spec.options = {{"skip-ground-truth", "", "do not write the val split's ground_truth.json", false}};
  return run_app(spec, argc, argv, [](AppContext& ctx) {
    const auto& options = ctx.config->options.data();
    if (options.dataset() != "nuscenes") {
      throw config_error("", "data.dataset",
                         "flexmap_prepare handles nuscenes (the synthetic world needs no preparation; Argoverse 2 "
                         "is upcoming), got '" +
                             options.dataset() + "'");
    }
    const auto& n = options.nuscenes();
    spdlog::info("flexmap_prepare: checking {} / {}", n.root(), n.version());
    const auto report = data::nuscenes::preflight(options);
    for (size_t s = 0; s < report.splits.size(); ++s) {
      spdlog::info("split {}: {} scenes, {} samples without problems", report.splits[s], report.scenes[s],
                   report.samples[s]);
    }
    spdlog::info("tables read in {:.1f} s; {} image files and {} map files checked", report.table_seconds,
                 report.images_checked, report.maps_checked);
    if (!report.problems.empty()) {
      for (const auto& p : report.problems) std::fprintf(stderr, "problem: %s\n", p.str().c_str());
      throw input_error(n.root(), std::to_string(report.problems.size()) + " problem(s) found (listed above)");
    }
    std::shared_ptr<const data::nuscenes::NuscenesDataset> val;
    for (const data::Split split : {data::Split::kTrain, data::Split::kVal}) {
      auto d = std::make_shared<const data::nuscenes::NuscenesDataset>(options, split);
      spdlog::info("GT cache {}: {} samples, {} elements", data::split_name(split), d->size(),
                   d->gt_cache().num_elements());
      if (split == data::Split::kVal) val = d;
    }
    if (!ctx.cli.flag("skip-ground-truth")) {
      const std::string path = n.cache_folder() + "/ground_truth_" + n.val_split() + ".json";
      write_ground_truth(*val, path);
      spdlog::info("wrote {}", path);
      std::printf("%s\n", path.c_str());
    }
    return 0;
  });
}
