#include "flexmap/model/vggt/aggregator.h"

#include <algorithm>
#include <optional>

#include <ATen/Parallel.h>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/blas.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/model/layers/activation_checkpoint.h"

namespace flexmap::model::vggt {
namespace {

// [1, 2, n, C] -> [B*S, n, C]: slot 0 for the reference frame `ref` of each sequence (the
// official code: frame 0), slot 1 for the rest.
torch::Tensor slice_expand_and_flatten(const torch::Tensor& token, int64_t b, int64_t s, int64_t ref) {
  const int64_t n = token.size(2), c = token.size(3);
  std::vector<torch::Tensor> parts;
  if (ref > 0) parts.push_back(token.narrow(1, 1, 1).expand({b, ref, n, c}));
  parts.push_back(token.narrow(1, 0, 1).expand({b, 1, n, c}));
  if (ref < s - 1) parts.push_back(token.narrow(1, 1, 1).expand({b, s - 1 - ref, n, c}));
  return torch::cat(parts, 1).reshape({b * s, n, c});
}

}  // namespace

const torch::Tensor& AggregatorOutput::layer(int64_t id) const {
  const auto it = std::find(layer_ids.begin(), layer_ids.end(), id);
  if (it == layer_ids.end()) throw runtime_error("aggregator", "layer " + std::to_string(id) + " was not requested");
  return layers[static_cast<size_t>(it - layer_ids.begin())];
}

torch::Dtype parse_dtype(const std::string& name) {
  if (name == "float32") return torch::kFloat32;
  if (name == "float16") return torch::kFloat16;
  if (name == "bfloat16") return torch::kBFloat16;
  throw config_error("", "model.geometry.dtype", "must be float32, float16 or bfloat16, got '" + name + "'");
}

AggregatorImpl::AggregatorImpl(const AggregatorOptions& o) : options(o) {
  // A strict load overwrites every weight (or throws): no random init needed before it.
  const SkipInit skip(!o.checkpoint().empty() && o.strict());
  const int64_t c = o.embed_dim();
  patch_embed = register_module("patch_embed", DinoPatchEmbed(o));
  frame_blocks = register_module("frame_blocks", torch::nn::ModuleList());
  global_blocks = register_module("global_blocks", torch::nn::ModuleList());
  const auto block =
      BlockOptions(c, o.num_heads()).mlp_ratio(o.mlp_ratio()).norm_eps(1e-5).qk_norm(true).init_values(0.01);
  for (int64_t i = 0; i < o.depth(); ++i) {
    frame_blocks->push_back(Block(block));
    global_blocks->push_back(Block(block));
  }
  camera_token = register_parameter("camera_token", torch::randn({1, 2, 1, c}) * 1e-6);
  register_token = register_parameter("register_token", torch::randn({1, 2, o.num_register_tokens(), c}) * 1e-6);
  to(parse_dtype(o.dtype()));
  if (!o.checkpoint().empty()) load_checkpoint(o.checkpoint());
  set_frozen(o.frozen());
}

void AggregatorImpl::load_checkpoint(const std::string& path) {
  load_checkpoint(path, options.checkpoint_prefix(), options.strict());
}

void AggregatorImpl::load_checkpoint(const std::string& path, const std::string& prefix, bool strict) {
  io::LoadSettings lo;
  lo.prefix = prefix;
  lo.strict = strict;
  io::load_state_dict(*this, path, lo);
}

void AggregatorImpl::set_frozen(bool frozen) {
  options.frozen(frozen);
  for (auto& p : parameters()) p.set_requires_grad(!frozen);
  train(is_training());
}

void AggregatorImpl::train(bool on) { torch::nn::Module::train(on && !options.frozen()); }

AggregatorOutput AggregatorImpl::forward(const torch::Tensor& images) {
  return forward_layers(images, options.out_layers());
}

AggregatorOutput AggregatorImpl::forward_layers(const torch::Tensor& images, const std::vector<int64_t>& layers,
                                                int64_t reference_frame) {
  if (images.dim() != 5 || images.size(2) != 3) {
    throw input_error("aggregator", "images must be [B, S, 3, H, W], got " + c10::str(images.sizes()));
  }
  if (reference_frame < 0 || reference_frame >= images.size(1)) {
    throw input_error("aggregator", "reference frame " + std::to_string(reference_frame) + " outside the " +
                                        std::to_string(images.size(1)) + " frames");
  }
  for (const auto id : layers) {
    if (id < 0 || id >= options.depth()) {
      throw input_error("aggregator",
                        "layer " + std::to_string(id) + " outside [0, " + std::to_string(options.depth()) + ")");
    }
  }
  if (options.frozen()) {
    torch::NoGradGuard no_grad;
    return run(images, layers, reference_frame);
  }
  return run(images, layers, reference_frame);
}

torch::Tensor AggregatorImpl::run_block(const Block& block, const torch::Tensor& x, const RopeTables& rope) {
  const std::shared_ptr<BlockImpl> impl = block.ptr();
  if (options.activation_checkpointing() && !options.frozen() && torch::GradMode::is_enabled()) {
    return checkpoint([impl, rope](const torch::Tensor& in) { return impl->forward(in, rope); }, x, impl->parameters());
  }
  return impl->forward(x, rope);
}

AggregatorOutput AggregatorImpl::run(const torch::Tensor& images, const std::vector<int64_t>& layers,
                                     int64_t reference_frame) {
  const int64_t b = images.size(0), s = images.size(1), h = images.size(3), w = images.size(4);
  const int64_t ps = options.patch_size(), c = options.embed_dim();
  const auto dtype = camera_token.scalar_type();
  const auto dev = camera_token.device();
  // CPU inference with several threads parallelises per block itself (BlockImpl::forward_rows):
  // keep OpenBLAS single-threaded for the whole forward, so that no BLAS worker spins between the
  // parallel regions.
  std::optional<threading::ScopedBlasThreads> single_blas;
  if (!torch::GradMode::is_enabled() && dev.is_cpu() && at::get_num_threads() > 1) single_blas.emplace(1);

  // Normalise as the official code (float32), then run in the weights' dtype.
  const auto mean = torch::tensor({0.485f, 0.456f, 0.406f}, torch::TensorOptions(dev)).view({1, 1, 3, 1, 1});
  const auto stdv = torch::tensor({0.229f, 0.224f, 0.225f}, torch::TensorOptions(dev)).view({1, 1, 3, 1, 1});
  const auto x = ((images.to(dev, torch::kFloat32) - mean) / stdv).to(dtype).view({b * s, 3, h, w});

  const auto patches = patch_embed(x);  // [B*S, hp*wp, C]
  const auto camera = slice_expand_and_flatten(camera_token, b, s, reference_frame);
  const auto registers = slice_expand_and_flatten(register_token, b, s, reference_frame);
  auto tokens = torch::cat({camera, registers, patches}, 1);  // [B*S, P, C]
  const int64_t p = tokens.size(1);

  const auto pos = frame_positions(patch_start_idx(), h / ps, w / ps, dev);  // [P, 2]
  const auto rope_frame = make_rope_tables(pos, c / options.num_heads(), options.rope_freq(), dtype);
  const auto rope_global = repeat_rope_tables(rope_frame, s);

  const int64_t last = options.depth() - 1;
  AggregatorOutput out;
  out.patch_start_idx = patch_start_idx();
  out.layer_ids = layers;
  out.layers.resize(layers.size());
  for (int64_t i = 0; i <= last; ++i) {
    const auto frame = run_block(Block(frame_blocks->ptr<BlockImpl>(i)), tokens.view({b * s, p, c}), rope_frame);
    const auto global = run_block(Block(global_blocks->ptr<BlockImpl>(i)), frame.view({b, s * p, c}), rope_global);
    const bool wanted = std::find(layers.begin(), layers.end(), i) != layers.end();
    if (wanted) {
      const auto cat = torch::cat({frame.view({b, s, p, c}), global.view({b, s, p, c})}, -1);  // [B, S, P, 2C0]
      for (size_t k = 0; k < layers.size(); ++k) {
        if (layers[k] == i) out.layers[k] = cat;
      }
    }
    if (i == last) {
      out.camera_tokens =
          torch::cat({frame.view({b, s, p, c}).select(2, 0), global.view({b, s, p, c}).select(2, 0)}, -1);
    }
    tokens = global;
  }
  return out;
}

}  // namespace flexmap::model::vggt
