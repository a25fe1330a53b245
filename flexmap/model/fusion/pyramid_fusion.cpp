#include "flexmap/model/fusion/pyramid_fusion.h"

#include <spdlog/spdlog.h>
#include "flexmap/core/error.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/fusion/dpt_pos_embed.h"
#include "flexmap/model/layers/activation_checkpoint.h"

namespace flexmap::model {
namespace nn = torch::nn;

namespace {

nn::Conv2d conv3x3(int64_t in, int64_t out, bool bias) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1).bias(bias));
}

bool is_output_conv(const std::string& entry) { return entry.find("scratch.output_conv1.") != std::string::npos; }

}  // namespace

DptScratchImpl::DptScratchImpl(const std::vector<int64_t>& in, int64_t f) {
  layer1_rn = register_module("layer1_rn", conv3x3(in[0], f, false));
  layer2_rn = register_module("layer2_rn", conv3x3(in[1], f, false));
  layer3_rn = register_module("layer3_rn", conv3x3(in[2], f, false));
  layer4_rn = register_module("layer4_rn", conv3x3(in[3], f, false));
  refinenet1 = register_module("refinenet1", FeatureFusionBlock(f, true));
  refinenet2 = register_module("refinenet2", FeatureFusionBlock(f, true));
  refinenet3 = register_module("refinenet3", FeatureFusionBlock(f, true));
  refinenet4 = register_module("refinenet4", FeatureFusionBlock(f, false));
  output_conv1 = register_module("output_conv1", conv3x3(f, f, true));
}

PyramidFusionImpl::PyramidFusionImpl(const FusionOptions& o, int64_t dim_in, int64_t ps) : options(o), patch_size(ps) {
  const auto& oc = o.out_channels();
  if (oc.size() != 4) {
    throw config_error("", "model.fusion.out_channels",
                       "the DPT fusion has exactly 4 levels, got " + std::to_string(oc.size()));
  }
  norm = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({dim_in}).eps(1e-5)));
  projects = register_module("projects", nn::ModuleList());
  for (const auto c : oc) projects->push_back(nn::Conv2d(nn::Conv2dOptions(dim_in, c, 1)));
  resize_layers = register_module("resize_layers", nn::ModuleList());
  resize_layers->push_back(nn::ConvTranspose2d(nn::ConvTranspose2dOptions(oc[0], oc[0], 4).stride(4)));
  resize_layers->push_back(nn::ConvTranspose2d(nn::ConvTranspose2dOptions(oc[1], oc[1], 2).stride(2)));
  resize_layers->push_back(nn::Identity());
  resize_layers->push_back(nn::Conv2d(nn::Conv2dOptions(oc[3], oc[3], 3).stride(2).padding(1)));
  scratch = register_module("scratch", DptScratch(oc, o.features()));
  if (!o.init_from().empty()) load_from_vggt(o.init_from(), o.init_prefix());
}

std::vector<int64_t> PyramidFusionImpl::output_size(int64_t image_h, int64_t image_w) const {
  const int64_t ph = image_h / patch_size, pw = image_w / patch_size;
  return {ph * patch_size / options.down_ratio(), pw * patch_size / options.down_ratio()};
}

torch::Tensor PyramidFusionImpl::forward(const std::vector<torch::Tensor>& layers, int64_t patch_start_idx,
                                         int64_t image_h, int64_t image_w) {
  if (activation_checkpointing && torch::GradMode::is_enabled()) {
    return checkpoint([this, patch_start_idx, image_h, image_w](
                          const std::vector<torch::Tensor>& in) { return run(in, patch_start_idx, image_h, image_w); },
                      layers, parameters());
  }
  return run(layers, patch_start_idx, image_h, image_w);
}

torch::Tensor PyramidFusionImpl::run(const std::vector<torch::Tensor>& layers, int64_t patch_start_idx, int64_t image_h,
                                     int64_t image_w) {
  if (layers.size() != 4)
    throw runtime_error("pyramid fusion", "needs 4 token layers, got " + std::to_string(layers.size()));
  const int64_t ph = image_h / patch_size, pw = image_w / patch_size;
  const int64_t b = layers[0].size(0), s = layers[0].size(1);
  std::vector<torch::Tensor> levels;
  for (size_t k = 0; k < 4; ++k) {
    const auto& tokens = layers[k];  // [B, S, P, 2C0]
    if (tokens.dim() != 4 || tokens.size(2) != patch_start_idx + ph * pw) {
      throw runtime_error("pyramid fusion", "layer " + std::to_string(k) + " tokens " + c10::str(tokens.sizes()) +
                                                " do not fit a " + std::to_string(ph) + "x" + std::to_string(pw) +
                                                " patch grid");
    }
    auto x = norm(tokens.narrow(2, patch_start_idx, ph * pw).reshape({b * s, ph * pw, tokens.size(3)}));
    x = x.permute({0, 2, 1}).reshape({b * s, tokens.size(3), ph, pw});  // [N, 2C0, ph, pw]
    x = projects[k]->as<nn::Conv2d>()->forward(x);
    x = add_dpt_pos_embed(x, image_h, image_w);
    if (k == 0) x = resize_layers[0]->as<nn::ConvTranspose2d>()->forward(x);
    if (k == 1) x = resize_layers[1]->as<nn::ConvTranspose2d>()->forward(x);
    if (k == 3) x = resize_layers[3]->as<nn::Conv2d>()->forward(x);
    levels.push_back(std::move(x));
  }
  const auto size = output_size(image_h, image_w);
  const bool fuse = options.fuse_at_output_size(), refine = options.refine_at_output_size();
  // With fuse_at_output_size the finest level is at the output size, so refinenet2 resizes there.
  const auto l1 = scratch->layer1_rn(fuse ? resize_bilinear(levels[0], size) : levels[0]);
  const auto l2 = scratch->layer2_rn(levels[1]);
  const auto l3 = scratch->layer3_rn(levels[2]), l4 = scratch->layer4_rn(levels[3]);
  auto out = scratch->refinenet4->forward(l4, torch::Tensor(), {l3.size(2), l3.size(3)});
  out = scratch->refinenet3->forward(out, l3, {l2.size(2), l2.size(3)});
  out = scratch->refinenet2->forward(out, l2, {l1.size(2), l1.size(3)});
  if (options.conv_at_output_size()) {
    out = scratch->refinenet1->forward(out, l1, size, refine);
    out = scratch->output_conv1(out);
  } else {
    out = scratch->refinenet1->forward(out, l1, {});
    out = scratch->output_conv1(out);
    out = resize_bilinear(out, size);
  }
  out = add_dpt_pos_embed(out, image_h, image_w);
  return out.view({b, s, out.size(1), out.size(2), out.size(3)});  // [B, S, C, H', W']
}

void PyramidFusionImpl::load_from_vggt(const std::string& path, const std::string& prefix) {
  io::LoadSettings lo;
  lo.prefix = prefix;
  lo.strict = false;
  auto report = io::load_state_dict(*this, path, lo);
  // The checkpoint's output_conv1 (256 -> 128 for depth) may not fit features -> features.
  std::vector<std::string> skipped;
  auto& mm = report.mismatched;
  for (auto it = mm.begin(); it != mm.end();) {
    if (is_output_conv(*it)) {
      skipped.push_back(*it);
      it = mm.erase(it);
    } else {
      ++it;
    }
  }
  if (!report.clean()) {
    throw input_error(path, "cannot initialise model.fusion from '" + prefix + "*':\n" + report.describe());
  }
  spdlog::info("model.fusion: {} tensors from {} ({}*){}", report.loaded, path, prefix,
               skipped.empty() ? "" : ", output_conv1 kept random (shape differs)");
}

}  // namespace flexmap::model
