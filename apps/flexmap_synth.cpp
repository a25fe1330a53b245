// flexmap_synth: pictures of the synthetic world (camera images + view-frame GT in BEV as PNG) and
// the synthetic dataset written to disk in nuScenes on-disk format.
#include <cstdio>
#include <filesystem>

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/data/synthetic/av2_writer.h"
#include "flexmap/data/synthetic/nuscenes_writer.h"
#include "flexmap/data/synthetic/sample_drawing.h"
#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/data/synthetic/synthetic_factory.h"
#include "flexmap/experiment/app.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;
using namespace flexmap::data::synthetic;

int64_t parse_count(const std::string& text, const std::string& option) {
  try {
    size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used == text.size() && v >= 0) return v;
  } catch (const std::exception&) {
  }
  throw usage_error("--" + option + " expects a non-negative integer, got '" + text + "'");
}

Split parse_split(const std::optional<std::string>& text) {
  if (!text || *text == "train") return Split::kTrain;
  if (*text == "val") return Split::kVal;
  throw usage_error("--split must be train or val, got '" + *text + "'");
}

// A camera configuration name from data.camera_configs, or a comma-separated list of streams.
std::vector<std::string> parse_cameras(const data::DataOptions& options, const std::optional<std::string>& text) {
  if (!text || text->empty()) return {};
  const auto it = options.camera_configs().find(*text);
  if (it != options.camera_configs().end()) return it->second;
  return split_list(*text);
}

}  // namespace

int main(int argc, char** argv) {
  AppSpec spec{"flexmap_synth",
               "Draw synthetic samples (camera images + view-frame GT in BEV, PNG) or write the synthetic "
               "dataset in nuScenes or Argoverse 2 on-disk format.",
               /*uses_config=*/true,
               {}};
  spec.options = {
      {"split", "NAME", "train (default) or val", false},
      {"index", "N", "sample index to draw (repeatable; default 0)", true},
      {"cameras", "NAME", "camera configuration or comma-separated streams (default: the whole rig)", false},
      {"output", "DIR", "folder for the PNGs (default: <work dir>/synthetic)", false},
      {"row-height", "PX", "height of one camera row in the PNG (default 256)", false},
      {"nuscenes", "DIR", "write the dataset in nuScenes format to DIR instead of drawing", false},
      {"av2", "DIR", "write the dataset in Argoverse 2 layout to DIR instead of drawing", false},
      {"scenes", "N", "with --nuscenes / --av2: scenes per split (default: all of the config's)", false},
      {"image-scale", "K", "with --av2: the written images are data.image_size x K (default 2)", false},
      {"version", "NAME", "with --nuscenes: the table folder (default v1.0-synthetic)", false},
      {"image-size", "WxH", "with --nuscenes: the written image size (default 1600x900, as nuScenes)", false}};
  return run_app(spec, argc, argv, [](AppContext& ctx) {
    const auto& options = ctx.config->options.data();
    if (const auto dir = ctx.cli.value("nuscenes")) {
      NuscenesWriteSettings w;
      w.root = *dir;
      if (const auto v = ctx.cli.value("version")) w.version = *v;
      if (const auto n = ctx.cli.value("scenes")) w.max_scenes = parse_count(*n, "scenes");
      if (const auto size = ctx.cli.value("image-size")) {
        const auto x = size->find('x');
        if (x == std::string::npos) throw usage_error("--image-size expects WxH, e.g. 1600x900, got '" + *size + "'");
        w.image_width = parse_count(size->substr(0, x), "image-size");
        w.image_height = parse_count(size->substr(x + 1), "image-size");
      }
      const auto summary = write_nuscenes(options, w);
      std::printf("wrote %lld scenes, %lld samples, %lld images to %s\n", static_cast<long long>(summary.scenes),
                  static_cast<long long>(summary.samples), static_cast<long long>(summary.images), dir->c_str());
      return 0;
    }
    if (const auto dir = ctx.cli.value("av2")) {
      Av2WriteOptions w;
      w.root = *dir;
      if (const auto n = ctx.cli.value("scenes")) w.max_scenes = parse_count(*n, "scenes");
      if (const auto k = ctx.cli.value("image-scale")) w.image_scale = parse_count(*k, "image-scale");
      const auto summary = write_av2(options, w);
      std::printf("wrote %lld logs, %lld samples, %lld images to %s\n", static_cast<long long>(summary.logs),
                  static_cast<long long>(summary.samples), static_cast<long long>(summary.images), dir->c_str());
      return 0;
    }
    const auto dataset = make_synthetic_dataset(options, parse_split(ctx.cli.value("split")));
    const auto cameras = parse_cameras(options, ctx.cli.value("cameras"));
    const std::string out_dir = ctx.cli.value("output").value_or(ctx.work_dir + "/synthetic");
    std::filesystem::create_directories(out_dir);
    std::vector<int64_t> indices;
    for (const auto& text : ctx.cli.values("index")) indices.push_back(parse_count(text, "index"));
    if (indices.empty()) indices.push_back(0);
    for (const int64_t index : indices) {
      const auto sample = dataset->sample(index, {cameras});
      const auto row_height = ctx.cli.value("row-height");
      const int64_t height = row_height ? parse_count(*row_height, "row-height") : 256;
      if (height < 32 || height > 2048) throw usage_error("--row-height must be in [32, 2048]");
      cv::Mat picture = draw_sample(sample, options.gt(), static_cast<int>(height));
      cv::cvtColor(picture, picture, cv::COLOR_RGB2BGR);
      const std::string file = out_dir + "/" + sample.token + ".png";
      if (!cv::imwrite(file, picture)) throw runtime_error(file, "cannot write PNG");
      spdlog::info("flexmap_synth: {} ({} views) -> {}", sample.token, sample.views.size(), file);
      std::printf("%s\n", file.c_str());
    }
    return 0;
  });
}
