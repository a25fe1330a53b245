#pragma once
// The deployable FlexMap (docs/deployment.md): the inference path of a trained model (geometry
// transformer, fusion, enhancer, decoder; the last decoder layer decoded to the top-k (query,
// class) pairs per view, points in metres of each view frame) as one TorchScript module with the
// parameters inside and the metadata in the archive ("extra/flexmap.json"). It needs no library of
// this project: torch::jit::load in C++ or torch.jit.load in Python runs it.
//
//   forward(images [1, S, 3, H, W] float32 in [0, 1], S = V*T frames in time-major order s = t*V + v,
//           the latest frame's views last)
//     -> (scores [1, V, K] float32, labels [1, V, K] int64, points [1, V, K, P, 2] float32, metres)
//
// Tracing fixes the shapes: each exported configuration (V views, T frames) is a traced method
// `run_v<V>_t<T>`, and forward picks the one whose S matches the input; any other shape, dtype or
// image size is a RuntimeError naming the expected shapes. The parameters are shared, so several
// configurations cost one copy of the weights.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/script.h>
#include <nlohmann/json.hpp>

#include "flexmap/model/flexmap.h"

namespace flexmap::deploy {

struct ExportTarget {
  int64_t views = 6;   // V
  int64_t frames = 1;  // T
  std::string method() const { return "run_v" + std::to_string(views) + "_t" + std::to_string(frames); }
};

struct ExportSettings {
  std::vector<ExportTarget> targets = {{}};
  int64_t height = 294, width = 518;  // model input size, multiples of the patch size
  int64_t top_k = 50;                 // predictions per view (eval.top_k)
  std::vector<double> bev_range = {-30.0, -30.0, 30.0, 30.0};
  std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  std::string config_text;  // the resolved experiment config (YAML), kept in the metadata
  std::string checkpoint;   // where the weights came from
  bool bf16 = false;        // export.bf16: the geometry transformer's weights cast to bfloat16
};

// The metadata stored beside the module (also what read_export_metadata returns).
nlohmann::json export_metadata(const model::FlexMap& model, const ExportSettings& settings);

// Traces the model (put in eval mode, its parameters made non-trainable; with settings.bf16 its
// geometry transformer cast to bfloat16) for every target and checks each traced method against
// the eager model on a second random input (1e-4, or 2e-2 with bf16 weights, whose 8-bit mantissa
// the traced and the eager kernels round differently; throws an Error naming the target
// otherwise). The model's device is the export's device.
torch::jit::Module export_model(model::FlexMap& model, const ExportSettings& settings);

// Writes the module with its metadata atomically.
void save_export(const torch::jit::Module& module, const nlohmann::json& metadata, const std::string& path);

// An exported model and its metadata (torch::jit::load; errors name the file).
struct LoadedExport {
  torch::jit::Module module;
  nlohmann::json metadata;
};
LoadedExport load_export(const std::string& path, const torch::Device& device = torch::kCPU);

// The decoded outputs of one forward.
struct ExportOutputs {
  torch::Tensor scores, labels, points;  // [1, V, K], [1, V, K], [1, V, K, P, 2]
};
ExportOutputs run_export(torch::jit::Module& module, const torch::Tensor& images);

// "" when a and b hold the same predictions to `tol` (scores and points; labels equal), else what
// differs. Per view the elements are matched as sets: two scores within tol may come out in
// either order, and the K-th place may go to either of two such elements.
std::string compare_outputs(const ExportOutputs& a, const ExportOutputs& b, double tol);

// The eager model's outputs for the same input and target (what the exported method computes).
ExportOutputs run_eager(model::FlexMap& model, const torch::Tensor& images, const ExportTarget& target,
                        const ExportSettings& settings);

}  // namespace flexmap::deploy
