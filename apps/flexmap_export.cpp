// flexmap_export: a trained FlexMap as one TorchScript file (docs/deployment.md).
#include <cstdio>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/deploy/export_model.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/export_settings.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/flexmap.h"
#include "flexmap/training/checkpoint.h"

namespace {

using namespace flexmap;
using namespace flexmap::experiment;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_export(AppContext& ctx) {
  const ExperimentOptions& opts = ctx.config->options;
  const auto& cli = ctx.cli;
  const auto checkpoint = cli.value("checkpoint");
  if (!checkpoint) throw usage_error("give --checkpoint (a checkpoint folder or model.pt; see flexmap_export --help)");
  if (cli.value("camera-config") && cli.value("views")) {
    throw usage_error("--camera-config and --views are exclusive (see flexmap_export --help)");
  }
  deploy::ExportSettings s = export_settings(opts);
  std::vector<int64_t> views;
  if (const auto v = cli.positive_list("views")) {
    views = *v;
  } else {
    const std::string name = cli.value("camera-config").value_or(opts.export_options().camera_config());
    const auto it = opts.data().camera_configs().find(name);
    if (it == opts.data().camera_configs().end()) {
      throw usage_error("--camera-config: '" + name + "' is not defined under data.camera_configs");
    }
    views = {static_cast<int64_t>(it->second.size())};
  }
  const std::vector<int64_t> frames =
      cli.positive_list("frames").value_or(std::vector<int64_t>{opts.export_options().num_frames()});
  s.targets.clear();
  for (const int64_t v : views) {
    for (const int64_t t : frames) s.targets.push_back({v, t});
  }
  if (const auto image = cli.value("image")) {
    const size_t x = image->find('x');
    if (x == std::string::npos) throw usage_error("--image: expected HxW, got '" + *image + "'");
    try {
      size_t ph = 0, pw = 0;
      s.height = std::stoll(image->substr(0, x), &ph);
      s.width = std::stoll(image->substr(x + 1), &pw);
      if (ph != x || pw != image->size() - x - 1 || s.height < 1 || s.width < 1) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw usage_error("--image: expected HxW (positive integers), got '" + *image + "'");
    }
  }
  s.config_text = slurp(ctx.work_dir + "/config.yaml");
  s.checkpoint = *checkpoint;
  const std::string out = cli.value("out").value_or(ctx.work_dir + "/" + opts.export_options().output());

  model::FlexMap net(opts.model());
  net->to(torch::Device(opts.run().device()));
  const std::string file = training::model_file(*checkpoint);
  io::LoadSettings lo;
  lo.strict = true;
  io::load_state_dict(*net, file, lo);
  spdlog::info("model weights from {}", file);
  for (const auto& t : s.targets) {
    spdlog::info("tracing {}: images [1, {}, 3, {}, {}] (V={}, T={})", t.method(), t.views * t.frames, s.height,
                 s.width, t.views, t.frames);
  }
  torch::jit::Module module = deploy::export_model(net, s);
  deploy::save_export(module, deploy::export_metadata(net, s), out);
  spdlog::info("exported model: {} (checked against the eager model to {})", out,
               s.bf16 ? "2e-2, bf16 weights" : "1e-4");
  std::printf("exported model: %s\n", out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_export",
                        "Export a trained FlexMap model as one TorchScript file (docs/deployment.md).",
                        /*uses_config=*/true,
                        {}};
  spec.options = {
      {"checkpoint", "PATH", "checkpoint folder or model.pt to export", false},
      {"out", "FILE", "output file (default: export.output in the work dir)", false},
      {"camera-config", "NAME", "export for this configuration's number of views (default: export.camera_config)",
       false},
      {"views", "LIST", "numbers of views to export, comma separated (instead of --camera-config)", false},
      {"frames", "LIST", "numbers of frames T to export, comma separated (default: export.num_frames)", false},
      {"image", "HxW", "model input size (default: data.image_size)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run_export);
}
