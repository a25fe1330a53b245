#pragma once
// The model flexmap_infer and flexmap_bench run: an exported TorchScript file (export_model.h) or a
// checkpoint built from the config's model options, behind one interface with the export's inputs
// and outputs, so that both give the same predictions on the same images.
#include <optional>
#include <string>

#include "flexmap/deploy/export_model.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/model/model_options.h"

namespace flexmap::deploy {

class InferenceModel {
 public:
  // `path`: an export (a TorchScript archive with FlexMap metadata) or a checkpoint folder /
  // model.pt, built from `model_options` and loaded strictly. `defaults` are the settings of a
  // checkpoint (image size, top_k, bev_range, classes; its targets are not used: any V and T run);
  // an export brings its own. Throws an Error naming the file when it is neither.
  static InferenceModel open(const std::string& path, const model::ModelOptions& model_options,
                             const ExportSettings& defaults, const torch::Device& device);

  bool exported() const { return exported_.has_value(); }
  const ExportSettings& settings() const { return settings_; }
  const std::string& path() const { return path_; }
  // images [1, V*T, 3, H, W] at settings().height x width. An export runs only its targets (an
  // error lists them otherwise).
  ExportOutputs run(const torch::Tensor& images, const ExportTarget& target);

 private:
  std::string path_;
  ExportSettings settings_;
  std::optional<LoadedExport> exported_;
  model::FlexMap eager_{nullptr};
};

// The predictions of view `view` of one run as result-file elements (metres, view frame).
std::vector<evaluation::ResultElement> view_elements(const ExportOutputs& outputs, int64_t view);

// The settings recorded in an export's metadata.
ExportSettings settings_from_metadata(const nlohmann::json& metadata, const std::string& path);

}  // namespace flexmap::deploy
