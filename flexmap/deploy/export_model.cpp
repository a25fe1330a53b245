#include "flexmap/deploy/export_model.h"

#include <set>
#include <sstream>
#include <tuple>

#include <torch/csrc/jit/frontend/resolver.h>
#include <torch/csrc/jit/passes/tensorexpr_fuser.h>
#include <torch/version.h>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/deploy/traced_module.h"
#include "flexmap/inference/predict.h"

#ifndef FLEXMAP_VERSION
#define FLEXMAP_VERSION "unknown"
#endif

namespace flexmap::deploy {

namespace {

constexpr const char* kMetadataFile = "flexmap.json";

// Names for compiling the forward without Python: torch.* and RuntimeError.
struct ForwardResolver : torch::jit::NativeResolver {
  std::shared_ptr<torch::jit::SugaredValue> resolveValue(const std::string& name, torch::jit::GraphFunction& m,
                                                         const torch::jit::SourceRange& loc) override {
    if (name == "RuntimeError") return std::make_shared<torch::jit::ExceptionValue>("RuntimeError");
    return NativeResolver::resolveValue(name, m, loc);
  }
};

// The TorchScript forward: the shape check and the choice of the traced method.
std::string forward_source(const ExportSettings& s) {
  std::ostringstream src;
  std::string expected;
  for (const ExportTarget& t : s.targets) {
    expected += (expected.empty() ? "" : ", ") + std::to_string(t.views * t.frames) + " (V=" + std::to_string(t.views) +
                ", T=" + std::to_string(t.frames) + ")";
  }
  src << "def forward(self, images: Tensor) -> Tuple[Tensor, Tensor, Tensor]:\n"
      << "    if images.dim() == 5 and images.size(0) == 1 and images.size(2) == 3 and images.size(3) == " << s.height
      << " and images.size(4) == " << s.width << " and images.is_floating_point() and images.element_size() == 4:\n";
  for (const ExportTarget& t : s.targets) {
    src << "        if images.size(1) == " << t.views * t.frames << ":\n"
        << "            return self." << t.method() << "(images)\n";
  }
  src << "    raise RuntimeError(\"FlexMap export: expected images [1, S, 3, " << s.height << ", " << s.width
      << "] float32 in [0, 1] (S = V*T frames, time-major) with S one of " << expected
      << "; got \" + str(images.shape))\n";
  return src.str();
}

void check_settings(const ExportSettings& s, const model::FlexMap& model) {
  if (s.targets.empty()) throw usage_error("export: no camera configuration to export");
  std::set<int64_t> frames;
  for (const ExportTarget& t : s.targets) {
    if (t.views < 1 || t.frames < 1) {
      throw usage_error("export: views and frames must be >= 1, got V=" + std::to_string(t.views) +
                        " T=" + std::to_string(t.frames));
    }
    if (!frames.insert(t.views * t.frames).second) {
      throw usage_error("export: two configurations have S = V*T = " + std::to_string(t.views * t.frames) +
                        " input frames; forward could not tell them apart (export them to separate files)");
    }
  }
  const int64_t patch = model->options.geometry().patch_size();
  if (s.height < patch || s.width < patch || s.height % patch != 0 || s.width % patch != 0) {
    throw usage_error("export: the image size " + std::to_string(s.height) + "x" + std::to_string(s.width) +
                      " must be positive multiples of the patch size " + std::to_string(patch));
  }
  if (s.bev_range.size() != 4) throw usage_error("export: bev_range needs 4 numbers");
  if (s.top_k < 1) throw usage_error("export: top_k must be >= 1");
}

torch::jit::Stack as_stack(const ExportOutputs& o) {
  return {c10::ivalue::Tuple::create({o.scores, o.labels, o.points})};
}

ExportOutputs from_ivalue(const c10::IValue& v, const std::string& what) {
  if (!v.isTuple() || v.toTupleRef().elements().size() != 3) {
    throw runtime_error(what, "expected a tuple (scores, labels, points)");
  }
  const auto& e = v.toTupleRef().elements();
  return {e[0].toTensor(), e[1].toTensor(), e[2].toTensor()};
}

}  // namespace

ExportOutputs run_eager(model::FlexMap& model, const torch::Tensor& images, const ExportTarget& target,
                        const ExportSettings& settings) {
  torch::NoGradGuard no_grad;
  const int64_t v = target.views, t = target.frames;
  const auto ids = model::time_major_ids(v, t);
  const auto out = model->forward(images, ids.stream_ids.to(images.device()), ids.time_ids.to(images.device()));
  const int64_t last = out.logits.size(0) - 1;
  const auto logits = out.logits[last][0].narrow(0, (t - 1) * v, v);                      // [V, N, C]
  const auto points = out.points[last][0].narrow(0, (t - 1) * v, v).to(torch::kFloat32);  // [V, N, P, 2]
  const inference::TopK d = inference::decode_top_k(logits, points, settings.top_k, settings.bev_range);
  return {d.scores.unsqueeze(0), d.labels.unsqueeze(0), d.points.unsqueeze(0)};
}

nlohmann::json export_metadata(const model::FlexMap& model, const ExportSettings& s) {
  nlohmann::json targets = nlohmann::json::array();
  for (const ExportTarget& t : s.targets) {
    const auto ids = model::time_major_ids(t.views, t.frames);
    std::vector<int64_t> stream(ids.stream_ids.data_ptr<int64_t>(),
                                ids.stream_ids.data_ptr<int64_t>() + ids.stream_ids.numel());
    std::vector<int64_t> time(ids.time_ids.data_ptr<int64_t>(),
                              ids.time_ids.data_ptr<int64_t>() + ids.time_ids.numel());
    targets.push_back({{"views", t.views},
                       {"frames", t.frames},
                       {"input_frames", t.views * t.frames},
                       {"method", t.method()},
                       {"stream_ids", stream},
                       {"time_ids", time}});
  }
  const auto& dec = model->options.decoder();
  return {{"format", "flexmap-torchscript"},
          {"format_version", 1},
          {"project_version", FLEXMAP_VERSION},
          {"libtorch_version", TORCH_VERSION},
          {"classes", s.classes},
          {"bev_range", s.bev_range},
          {"frame", "view"},
          {"units", "m"},
          {"image_size", {s.height, s.width}},
          {"top_k", s.top_k},
          {"num_points", dec.num_points()},
          {"targets", targets},
          {"input",
           "images [1, S, 3, H, W] float32 RGB in [0, 1], S = V*T frames in time-major order s = t*V + v (the "
           "latest frame's V views last), resized to image_size"},
          {"outputs",
           "scores [1, V, K] float32 (sigmoid), labels [1, V, K] int64 (index into classes), points [1, V, K, P, 2] "
           "float32 metres in each view frame, K = top_k, P = num_points"},
          {"geometry_dtype", c10::toString(model->aggregator->camera_token.scalar_type())},
          {"checkpoint", s.checkpoint},
          {"config", s.config_text}};
}

torch::jit::Module export_model(model::FlexMap& model, const ExportSettings& settings) {
  check_settings(settings, model);
  model->eval();
  for (auto& p : model->parameters()) p.requires_grad_(false);
  if (settings.bf16) model->aggregator->to(torch::kBFloat16);
  const torch::Device device = model->parameters().front().device();
  torch::jit::Module module = mirror_module(*model, "__torch__.flexmap.FlexMapExport", "model");
  const auto options = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  for (const ExportTarget& t : settings.targets) {
    torch::manual_seed(1);
    const auto example = torch::rand({1, t.views * t.frames, 3, settings.height, settings.width}, options);
    add_traced_method(module, t.method(), {example}, [&](const std::vector<torch::Tensor>& in) {
      return as_stack(run_eager(model, in[0], t, settings));
    });
  }
  try {
    module.define(forward_source(settings), std::make_shared<ForwardResolver>());
  } catch (const std::exception& e) {
    throw runtime_error("export: defining forward", e.what());
  }
  // The trace must not have frozen anything that depends on the image content.
  for (const ExportTarget& t : settings.targets) {
    torch::manual_seed(2);
    const auto images = torch::rand({1, t.views * t.frames, 3, settings.height, settings.width}, options);
    const ExportOutputs eager = run_eager(model, images, t, settings);
    const ExportOutputs traced = run_export(module, images);
    const std::string why = compare_outputs(eager, traced, settings.bf16 ? 2e-2 : 1e-4);
    if (!why.empty())
      throw runtime_error("export: " + t.method(), "the traced model differs from the eager one: " + why);
  }
  return module;
}

std::string compare_outputs(const ExportOutputs& a, const ExportOutputs& b, double tol) {
  for (const auto& [x, y, what] :
       {std::make_tuple(a.scores, b.scores, "scores"), std::make_tuple(a.labels, b.labels, "labels"),
        std::make_tuple(a.points, b.points, "points")}) {
    if (x.sizes() != y.sizes())
      return std::string(what) + " shapes " + c10::str(x.sizes()) + " and " + c10::str(y.sizes());
  }
  for (const auto* o : {&a, &b}) {
    if (!torch::isfinite(o->scores).all().item<bool>() || !torch::isfinite(o->points).all().item<bool>()) {
      return std::string(o == &a ? "the first" : "the second") + " outputs hold non-finite scores or points";
    }
  }
  const auto as = a.scores.cpu().to(torch::kFloat64), bs = b.scores.cpu().to(torch::kFloat64);
  const auto al = a.labels.cpu(), bl = b.labels.cpu();
  const auto ap = a.points.cpu().to(torch::kFloat64), bp = b.points.cpu().to(torch::kFloat64);
  const int64_t views = as.size(1), k = as.size(2);
  for (int64_t v = 0; v < views; ++v) {
    // Elements are matched as a set: two scores within tol may come out in either order, and the
    // K-th place may go to either of two such elements.
    const double kth = std::min(as[0][v][k - 1].item<double>(), bs[0][v][k - 1].item<double>());
    std::vector<bool> used(static_cast<size_t>(k), false);
    for (int64_t i = 0; i < k; ++i) {
      const double si = as[0][v][i].item<double>();
      bool found = false;
      for (int64_t j = 0; j < k && !found; ++j) {
        if (used[static_cast<size_t>(j)] || al[0][v][i].item<int64_t>() != bl[0][v][j].item<int64_t>()) continue;
        if (!(std::abs(si - bs[0][v][j].item<double>()) <= tol)) continue;
        if (!((ap[0][v][i] - bp[0][v][j]).abs().max().item<double>() <= tol)) continue;
        used[static_cast<size_t>(j)] = found = true;
      }
      if (!found && si > kth + tol) {
        return "view " + std::to_string(v) + ": prediction " + std::to_string(i) + " (score " + std::to_string(si) +
               ", class " + std::to_string(al[0][v][i].item<int64_t>()) + ") has no counterpart within " +
               std::to_string(tol);
      }
    }
  }
  return "";
}

void save_export(const torch::jit::Module& module, const nlohmann::json& metadata, const std::string& path) {
  torch::jit::ExtraFilesMap extra{{kMetadataFile, metadata.dump(2)}};
  // In memory first: libtorch's writer ends the process when its stream fails (a full disk), as it
  // throws from a destructor; write_file_atomic reports such a failure as an error instead.
  std::ostringstream bytes;
  module.save(bytes, extra);
  write_file_atomic(path, bytes.str());
}

LoadedExport load_export(const std::string& path, const torch::Device& device) {
  torch::jit::ExtraFilesMap extra{{kMetadataFile, ""}};
  LoadedExport out;
  try {
    out.module = torch::jit::load(path, device, extra);
  } catch (const c10::Error& e) {
    const std::string what = e.what_without_backtrace();
    throw input_error(path, "cannot load the TorchScript model: " + first_line(what));
  } catch (const std::exception& e) {
    throw input_error(path, std::string("cannot load the TorchScript model: ") + e.what());
  }
  try {
    out.metadata = nlohmann::json::parse(extra.at(kMetadataFile));
  } catch (const std::exception& e) {
    throw input_error(path, std::string("no FlexMap metadata (extra/") + kMetadataFile + "): " + e.what());
  }
  if (!out.metadata.is_object() || !out.metadata.contains("format") || !out.metadata["format"].is_string() ||
      out.metadata["format"] != "flexmap-torchscript") {
    throw input_error(path, "not a FlexMap export (metadata format is not flexmap-torchscript)");
  }
  out.module.eval();
  return out;
}

ExportOutputs run_export(torch::jit::Module& module, const torch::Tensor& images) {
  // TorchScript's tensor-expression fuser on the CPU: where libtorch was built with LLVM (Debian's
  // 2.6) the profiling executor compiles fused CPU kernels through LLVM on the second call of each
  // input shape, which took minutes for this model (tests ran until killed in the build matrix's
  // trixie-cuda root). 1.13 does not fuse on the CPU by default; the project does not on any
  // release. The setting is process-wide: after a CPU run, a CUDA export in the same process runs
  // unfused too (libtorch has no CPU-only switch on every release).
  if (images.is_cpu()) torch::jit::setTensorExprFuserEnabled(false);
  torch::NoGradGuard no_grad;
  return from_ivalue(module.forward({images}), "exported forward");
}

}  // namespace flexmap::deploy
