// flexmap_prepare: checks a dataset copy and prepares it for training and evaluation
// (docs/datasets.md), for nuScenes and Argoverse 2: a preflight that lists every problem found,
// then the GT cache of each split, then the val split's ground_truth.json in the result-file
// format (camera metadata and ego poses included), against which an external BEV method's
// ego-frame predictions are scored with `flexmap_eval --predictions P --ground-truth G` (the
// paper's baseline protocol).
#include <cstdio>
#include <filesystem>
#include <functional>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/data/av2/av2_dataset.h"
#include "flexmap/data/av2/av2_preflight.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/preflight.h"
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
  ProgressOptions po;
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

[[noreturn]] void fail_with(const std::vector<data::Problem>& problems, const std::string& root) {
  for (const auto& p : problems) std::fprintf(stderr, "problem: %s\n", p.str().c_str());
  throw input_error(root, std::to_string(problems.size()) + " problem(s) found (listed above)");
}

// nuScenes: preflight, GT caches; returns the val dataset and its image paths.
std::shared_ptr<const data::Dataset> prepare_nuscenes(const data::DataOptions& options,
                                                      std::function<std::string(int64_t, size_t)>& image) {
  const auto& n = options.nuscenes();
  spdlog::info("flexmap_prepare: checking {} / {}", n.root(), n.version());
  const auto report = data::nuscenes::preflight(options);
  for (size_t s = 0; s < report.splits.size(); ++s) {
    spdlog::info("split {}: {} scenes, {} samples without problems", report.splits[s], report.scenes[s],
                 report.samples[s]);
  }
  spdlog::info("tables read in {:.1f} s; {} image files and {} map files checked", report.table_seconds,
               report.images_checked, report.maps_checked);
  if (!report.problems.empty()) fail_with(report.problems, n.root());
  std::shared_ptr<const data::nuscenes::NuscenesDataset> val;
  for (const data::Split split : {data::Split::kTrain, data::Split::kVal}) {
    auto d = std::make_shared<const data::nuscenes::NuscenesDataset>(options, split);
    spdlog::info("GT cache {}: {} samples, {} elements", data::split_name(split), d->size(),
                 d->gt_cache().num_elements());
    if (split == data::Split::kVal) val = d;
  }
  image = [val](int64_t i, size_t v) {
    return val->root() + "/" + val->index().samples[static_cast<size_t>(i)].cameras[v].filename;
  };
  return val;
}

// Argoverse 2: preflight, GT caches; returns the val dataset and its image paths.
std::shared_ptr<const data::Dataset> prepare_av2(const data::DataOptions& options,
                                                 std::function<std::string(int64_t, size_t)>& image) {
  const auto& a = options.av2();
  spdlog::info("flexmap_prepare: checking {}", a.root());
  const auto report = data::av2::preflight(options);
  for (size_t s = 0; s < report.splits.size(); ++s) {
    spdlog::info(
        "split {}: {} logs ({} excluded), {} samples of {} sweeps taken ({} dropped: a ring camera without "
        "an image within {} ms)",
        report.splits[s], report.logs[s], report.excluded[s], report.samples[s], report.candidates[s],
        report.dropped[s], a.camera_tolerance_ms());
  }
  spdlog::info("logs indexed in {:.1f} s; {} map archives checked", report.seconds, report.maps_checked);
  if (!report.problems.empty()) fail_with(report.problems, a.root());
  std::shared_ptr<const data::av2::Av2Dataset> val;
  for (const data::Split split : {data::Split::kTrain, data::Split::kVal}) {
    auto d = std::make_shared<const data::av2::Av2Dataset>(options, split);
    spdlog::info("GT cache {}: {} samples, {} elements", data::split_name(split), d->size(),
                 d->gt_cache().num_elements());
    if (split == data::Split::kVal) val = d;
  }
  image = [val](int64_t i, size_t v) {
    const auto& index = val->index();
    const auto& s = index.samples[static_cast<size_t>(i)];
    return data::av2::camera_image_path(index.log_dirs[static_cast<size_t>(s.log)], index.cameras[v],
                                        s.cameras[v].timestamp_ns);
  };
  return val;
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
    std::function<std::string(int64_t, size_t)> image;
    std::shared_ptr<const data::Dataset> val;
    std::string cache_folder, val_split;
    if (options.dataset() == "nuscenes") {
      val = prepare_nuscenes(options, image);
      cache_folder = options.nuscenes().cache_folder();
      val_split = options.nuscenes().val_split();
    } else if (options.dataset() == "av2") {
      val = prepare_av2(options, image);
      cache_folder = options.av2().cache_folder();
      val_split = options.av2().val_split();
    } else {
      throw config_error("", "data.dataset",
                         "flexmap_prepare handles nuscenes and av2 (the synthetic world needs no preparation), got '" +
                             options.dataset() + "'");
    }
    if (!ctx.cli.flag("skip-ground-truth")) {
      const std::string path = cache_folder + "/ground_truth_" + val_split + ".json";
      write_ground_truth(*val, image, path);
      spdlog::info("wrote {}", path);
      std::printf("%s\n", path.c_str());
    }
    return 0;
  });
}
