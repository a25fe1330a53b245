// flexmap_infer: a trained or exported FlexMap on camera images (docs/deployment.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/deploy/inference_model.h"
#include "flexmap/evaluation/drawing.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/export_settings.h"
#include "flexmap/inference/image_tensor.h"
#include "flexmap/inference/predict.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
namespace fs = std::filesystem;

// --images: a folder (its image files sorted by name) or a comma-separated list of files.
std::vector<std::string> image_paths(const std::string& arg) {
  std::vector<std::string> out;
  if (fs::is_directory(arg)) {
    for (const auto& entry : fs::directory_iterator(arg)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (entry.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp")) {
        out.push_back(entry.path().string());
      }
    }
    std::sort(out.begin(), out.end());
    if (out.empty()) throw usage_error("--images: no .jpg / .png / .bmp file in " + arg);
    return out;
  }
  return split_list(arg);
}

struct Outputs {
  evaluation::ResultFile predictions, ground_truth;
  std::vector<std::pair<std::string, cv::Mat>> pictures;  // file name, BGR picture
};

// One run's frames of the latest time step: predictions, and the drawings against `gt` (its
// frames carry the camera for the overlay, or none).
void add_run(const deploy::ExportOutputs& out, const std::vector<evaluation::ResultFrame>& gt,
             const std::vector<cv::Mat>& images, const evaluation::DrawSettings& ds, Outputs& o) {
  for (size_t v = 0; v < gt.size(); ++v) {
    evaluation::ResultFrame pred;
    pred.sample = gt[v].sample;
    pred.view = gt[v].view;
    pred.elements = deploy::view_elements(out, static_cast<int64_t>(v));
    const std::string stem = gt[v].sample + "_" + gt[v].view;
    o.pictures.emplace_back(stem + "_bev.png", evaluation::draw_bev_view(gt[v], &pred, ds));
    if (gt[v].camera) {
      cv::Mat bgr;
      cv::cvtColor(images[v], bgr, cv::COLOR_RGB2BGR);
      o.pictures.emplace_back(stem + "_cam.png", evaluation::draw_camera_view(gt[v], &pred, bgr, ds));
    }
    o.predictions.frames.push_back(std::move(pred));
  }
  o.ground_truth.frames.insert(o.ground_truth.frames.end(), gt.begin(), gt.end());
}

int run_infer(AppContext& ctx) {
  const ExperimentOptions& opts = ctx.config->options;
  const auto& cli = ctx.cli;
  const auto model_path = cli.value("model");
  if (!model_path) throw usage_error("give --model (an exported .pt or a checkpoint; see flexmap_infer --help)");
  const auto images_arg = cli.value("images");
  const auto samples_arg = cli.value("samples");
  if (static_cast<bool>(images_arg) == static_cast<bool>(samples_arg)) {
    throw usage_error("give exactly one of --images and --samples (see flexmap_infer --help)");
  }
  if (cli.value("camera-config") && cli.value("views")) throw usage_error("--camera-config and --views are exclusive");
  std::vector<std::string> names;
  if (const auto v = cli.value("views")) {
    for (int64_t i = 0; i < *cli.positive("views"); ++i) names.push_back("view" + std::to_string(i));
    if (samples_arg) throw usage_error("--samples needs --camera-config (the dataset's cameras), not --views");
  } else {
    const std::string name = cli.value("camera-config").value_or(opts.export_options().camera_config());
    const auto it = opts.data().camera_configs().find(name);
    if (it == opts.data().camera_configs().end()) {
      throw usage_error("--camera-config: '" + name + "' is not defined under data.camera_configs");
    }
    names = it->second;
  }
  const deploy::ExportTarget target{static_cast<int64_t>(names.size()),
                                    cli.positive("frames").value_or(opts.export_options().num_frames())};
  const deploy::ExportSettings defaults = export_settings(opts);
  deploy::InferenceModel model =
      deploy::InferenceModel::open(*model_path, opts.model(), defaults, torch::Device(opts.run().device()));
  const deploy::ExportSettings& s = model.settings();
  spdlog::info("{} model {}: V={} T={}, input {}x{}", model.exported() ? "exported" : "eager", *model_path,
               target.views, target.frames, s.height, s.width);
  const std::string out_dir = cli.value("out").value_or(ctx.work_dir);

  Outputs o;
  for (auto* f : {&o.predictions, &o.ground_truth}) {
    f->meta.bev_range = s.bev_range;
    f->meta.classes = s.classes;
  }
  evaluation::DrawSettings ds;
  ds.classes = s.classes;
  ds.bev_range = s.bev_range;
  ds.score_threshold = opts.eval().score_threshold();
  const int64_t frames = target.views * target.frames;
  auto images = torch::empty({1, frames, 3, s.height, s.width}, torch::kFloat32);
  const torch::Device device(opts.run().device());
  if (images_arg) {
    const auto paths = image_paths(*images_arg);
    if (static_cast<int64_t>(paths.size()) != frames) {
      throw usage_error("--images: " + std::to_string(paths.size()) + " image(s) given, the model takes V*T = " +
                        std::to_string(frames) + " (time-major: the V views of the oldest frame first)");
    }
    std::vector<cv::Mat> latest;
    for (int64_t i = 0; i < frames; ++i) {
      const cv::Mat rgb = inference::read_image(paths[static_cast<size_t>(i)], s.height, s.width);
      inference::copy_image(rgb, images[0][i], paths[static_cast<size_t>(i)]);
      if (i >= frames - target.views) latest.push_back(rgb);
    }
    std::vector<evaluation::ResultFrame> gt;  // no GT, no calibration: BEV drawings only
    for (const std::string& n : names) {
      evaluation::ResultFrame g;
      g.sample = "images";
      g.view = n;
      gt.push_back(std::move(g));
    }
    add_run(model.run(images.to(device), target), gt, latest, ds, o);
    spdlog::info("no calibration with --images: BEV drawings only (--samples draws the camera overlays)");
  } else {
    if (opts.data().image_size()[0] != s.height || opts.data().image_size()[1] != s.width) {
      throw usage_error("--samples: the model takes " + std::to_string(s.height) + "x" + std::to_string(s.width) +
                        " images but data.image_size is " + std::to_string(opts.data().image_size()[0]) + "x" +
                        std::to_string(opts.data().image_size()[1]) + " (--set data.image_size=[" +
                        std::to_string(s.height) + "," + std::to_string(s.width) + "])");
    }
    auto dataset = data::make_dataset(opts.data(), data::Split::kVal);
    const int64_t wanted = *cli.positive("samples");
    int64_t done = 0;
    for (int64_t index = 0; index < dataset->size() && done < wanted; ++index) {
      const auto sequence = dataset->sequence(index, target.frames);
      if (static_cast<int64_t>(sequence.size()) < target.frames) continue;  // a scene's first frames
      data::Sample latest;
      for (int64_t t = 0; t < target.frames; ++t) {
        data::Sample sample =
            dataset->sample(sequence[static_cast<size_t>(t)], {names, opts.data().gt().eval_num_points()});
        for (int64_t v = 0; v < target.views; ++v) {
          const auto& view = sample.views[static_cast<size_t>(v)];
          inference::copy_image(view.image, images[0][t * target.views + v], sample.token + "/" + view.name);
        }
        latest = std::move(sample);
      }
      std::vector<evaluation::ResultFrame> gt;
      std::vector<cv::Mat> pictures;
      for (const auto& view : latest.views) {
        gt.push_back(inference::ground_truth_frame(latest, view));
        pictures.push_back(view.image);
      }
      add_run(model.run(images.to(device), target), gt, pictures, ds, o);
      ++done;
    }
    if (done == 0) throw usage_error("--samples: no val sample has " + std::to_string(target.frames) + " frames");
    evaluation::write_result_file(out_dir + "/ground_truth.json", o.ground_truth, evaluation::FileKind::kGroundTruth);
  }
  evaluation::write_result_file(out_dir + "/predictions.json", o.predictions, evaluation::FileKind::kPredictions);
  for (const auto& [name, picture] : o.pictures) evaluation::write_png(out_dir + "/" + name, picture);
  std::printf("predictions: %s/predictions.json (%zu view frames)\ndrawings:    %s/*.png (%zu)\n", out_dir.c_str(),
              o.predictions.frames.size(), out_dir.c_str(), o.pictures.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_infer",
                        "Run a trained or exported FlexMap on camera images: predictions and drawings.",
                        /*uses_config=*/true,
                        {}};
  spec.options = {
      {"model", "PATH", "an exported model (flexmap_export) or a checkpoint folder / model.pt of the config", false},
      {"images", "DIR|LIST", "image files (a folder, sorted by name, or a comma list), V*T in time-major order", false},
      {"samples", "N", "instead of --images: the first N val samples of the config's dataset (with GT)", false},
      {"camera-config", "NAME", "the views (default: export.camera_config)", false},
      {"views", "N", "with --images: N views named view0.. (instead of --camera-config)", false},
      {"frames", "T", "frames per view (default: export.num_frames)", false},
      {"out", "DIR", "output folder (default: the work dir)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run_infer);
}
