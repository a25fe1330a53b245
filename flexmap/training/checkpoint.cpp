#include "flexmap/training/checkpoint.h"

#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"

namespace flexmap::training {
namespace fs = std::filesystem;

namespace {

io::NamedTensors module_tensors(const torch::nn::Module& model) {
  io::NamedTensors out;
  for (const auto& p : model.named_parameters()) out.emplace_back(p.key(), p.value().detach());
  for (const auto& b : model.named_buffers()) out.emplace_back(b.key(), b.value().detach());
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw input_error(path, "cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string checkpoint_folder(const std::string& checkpoints_dir, int64_t step) {
  return (fs::path(checkpoints_dir) / ("iter_" + std::to_string(step))).string();
}

std::string save_checkpoint(const std::string& checkpoints_dir, const torch::nn::Module& model,
                            torch::optim::Optimizer& optimizer, const TrainerState& state) {
  const fs::path final_dir = checkpoint_folder(checkpoints_dir, state.step);
  const std::string name = final_dir.filename().string();
  const fs::path tmp = fs::path(checkpoints_dir) / (name + ".tmp");
  std::error_code ec;
  fs::remove_all(tmp, ec);  // a write a crash interrupted
  fs::create_directories(tmp, ec);
  if (ec) throw runtime_error(tmp.string(), "cannot create the checkpoint folder: " + ec.message());
  try {
    io::save_state_dict((tmp / "model.pt").string(), module_tensors(model));
    {
      torch::serialize::OutputArchive archive;
      optimizer.save(archive);
      // Serialised in memory first: libtorch's archive writer ends the process when its stream
      // fails (it throws from a destructor), so a full disk must meet write_file_atomic only.
      std::ostringstream bytes;
      archive.save_to(bytes);
      write_file_atomic((tmp / "optimizer.pt").string(), bytes.str());
    }
    io::save_state_dict((tmp / "rng.pt").string(), {{"cpu", at::detail::getDefaultCPUGenerator().get_state()}});
    nlohmann::json j;
    j["step"] = state.step;
    j["sampler_position"] = state.step;
    j["config"] = state.config_yaml;
    j["hooks"] = state.hooks;
    write_file_atomic((tmp / "state.json").string(), j.dump(2) + "\n");
  } catch (...) {  // a full disk: no partial folder is left; `latest` still names the previous checkpoint
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::remove_all(final_dir, ec);
  fs::rename(tmp, final_dir, ec);
  if (ec) throw runtime_error(final_dir.string(), "cannot move the checkpoint into place: " + ec.message());
  write_file_atomic((fs::path(checkpoints_dir) / "latest").string(), name + "\n");
  return final_dir.string();
}

std::optional<std::string> latest_checkpoint(const std::string& checkpoints_dir) {
  const fs::path latest = fs::path(checkpoints_dir) / "latest";
  if (!fs::exists(latest)) return std::nullopt;
  std::string name = read_text(latest.string());
  while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
  const fs::path folder = fs::path(checkpoints_dir) / name;
  if (name.empty() || !fs::is_directory(folder)) {
    throw input_error(latest.string(), "names checkpoint '" + name + "', which does not exist");
  }
  return folder.string();
}

TrainerState resume_checkpoint(const std::string& folder, torch::nn::Module& model,
                               torch::optim::Optimizer& optimizer) {
  const fs::path dir(folder);
  TrainerState state;
  try {
    const auto j = nlohmann::json::parse(read_text((dir / "state.json").string()));
    state.step = j.at("step").get<int64_t>();
    state.config_yaml = j.value("config", "");
    if (j.contains("hooks")) state.hooks = j.at("hooks").get<HookStates>();
    // Checkpoints written before the schedule was a hook keep its base lr at the top level.
    if (j.contains("base_lr") && !state.hooks.count("lr_schedule"))
      state.hooks["lr_schedule"]["base_lr"] = j.at("base_lr").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw input_error((dir / "state.json").string(), std::string("malformed checkpoint state: ") + e.what());
  }
  io::LoadSettings lo;
  lo.strict = true;
  io::load_state_dict(model, (dir / "model.pt").string(), lo);
  const std::string opt_path = (dir / "optimizer.pt").string();
  if (!fs::exists(opt_path)) throw input_error(opt_path, "missing optimiser state");
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(opt_path);
    optimizer.load(archive);
  } catch (const c10::Error& e) {
    throw input_error(opt_path,
                      std::string("cannot read the optimiser state (truncated?): ") + e.what_without_backtrace());
  }
  const auto rng = io::read_state_dict((dir / "rng.pt").string());
  if (rng.empty() || rng[0].first != "cpu") throw input_error((dir / "rng.pt").string(), "no CPU generator state");
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(rng[0].second);
  return state;
}

std::string model_file(const std::string& path) {
  return fs::is_directory(path) ? (fs::path(path) / "model.pt").string() : path;
}

io::LoadReport load_weights(const std::string& path, torch::nn::Module& model) {
  const std::string file = model_file(path);
  // Shape mismatches are errors; missing / unexpected keys are reported.
  io::LoadSettings lo;
  lo.strict = false;
  auto report = io::load_state_dict(model, file, lo);
  if (!report.mismatched.empty()) throw input_error(file, "shape mismatch:\n" + report.describe());
  spdlog::info("loaded {} tensors from {}: {} missing, {} unexpected keys", report.loaded, file, report.missing.size(),
               report.unexpected.size());
  for (const auto& k : report.missing) spdlog::warn("  missing: {}", k);
  for (const auto& k : report.unexpected) spdlog::warn("  unexpected: {}", k);
  return report;
}

}  // namespace flexmap::training
