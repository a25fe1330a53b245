#include "flexmap/deploy/inference_model.h"

#include <filesystem>

#include "flexmap/core/error.h"
#include "flexmap/inference/predict.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/training/checkpoint.h"

namespace flexmap::deploy {

std::vector<evaluation::ResultElement> view_elements(const ExportOutputs& o, int64_t view) {
  return inference::view_elements({o.scores[0], o.labels[0], o.points[0]}, view);
}

ExportSettings settings_from_metadata(const nlohmann::json& m, const std::string& path) {
  try {
    ExportSettings s;
    s.targets.clear();
    for (const auto& t : m.at("targets"))
      s.targets.push_back({t.at("views").get<int64_t>(), t.at("frames").get<int64_t>()});
    s.height = m.at("image_size").at(0).get<int64_t>();
    s.width = m.at("image_size").at(1).get<int64_t>();
    s.top_k = m.at("top_k").get<int64_t>();
    s.bev_range = m.at("bev_range").get<std::vector<double>>();
    s.classes = m.at("classes").get<std::vector<std::string>>();
    s.config_text = m.value("config", "");
    s.checkpoint = m.value("checkpoint", "");
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw input_error(path + ": extra/flexmap.json", std::string("incomplete FlexMap metadata: ") + e.what());
  }
}

InferenceModel InferenceModel::open(const std::string& path, const model::ModelOptions& model_options,
                                    const ExportSettings& defaults, const torch::Device& device) {
  InferenceModel m;
  m.path_ = path;
  std::string not_export;
  if (std::filesystem::is_regular_file(path)) {
    try {
      m.exported_ = load_export(path, device);
    } catch (const Error& e) {
      not_export = e.what();
    }
  }
  if (m.exported_) {
    m.settings_ = settings_from_metadata(m.exported_->metadata, path);
    return m;
  }
  m.settings_ = defaults;
  try {
    m.eager_ = model::FlexMap(model_options);
    m.eager_->to(device);
    io::LoadSettings lo;
    lo.strict = true;
    io::load_state_dict(*m.eager_, training::model_file(path), lo);
    m.eager_->eval();
  } catch (const std::exception& e) {  // flexmap::Error and libtorch's c10::Error alike
    throw input_error(path, "neither a FlexMap export" + (not_export.empty() ? "" : " (" + not_export + ")") +
                                " nor a checkpoint of this config's model (" + e.what() + ")");
  }
  return m;
}

ExportOutputs InferenceModel::run(const torch::Tensor& images, const ExportTarget& target) {
  if (!exported_) return run_eager(eager_, images, target, settings_);
  bool known = false;
  std::string list;
  for (const ExportTarget& t : settings_.targets) {
    known = known || (t.views == target.views && t.frames == target.frames);
    list += (list.empty() ? "" : ", ") + std::string("V=") + std::to_string(t.views) + " T=" + std::to_string(t.frames);
  }
  if (!known) {
    throw usage_error(path_ + ": exported for " + list + ", not for V=" + std::to_string(target.views) +
                      " T=" + std::to_string(target.frames) + " (export it with flexmap_export --views / --frames)");
  }
  return run_export(exported_->module, images);
}

}  // namespace flexmap::deploy
