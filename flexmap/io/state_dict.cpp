#include "flexmap/io/state_dict.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/safetensors.h"
#include "flexmap/io/torch_zip.h"

namespace flexmap::io {
namespace {

std::string shape_str(torch::IntArrayRef shape) {
  std::ostringstream s;
  s << shape;
  return s.str();
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int64_t dtype_size(torch::Dtype dtype) { return static_cast<int64_t>(c10::elementSize(dtype)); }

std::unique_ptr<StateDictReader> open_state_dict(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw input_error(path, "checkpoint file not found");
  if (fs::file_size(path, ec) < 8) throw input_error(path, "file too small to be a checkpoint (truncated?)");
  if (is_zip_file(path)) return open_torch_zip(path);
  if (is_safetensors_file(path)) return open_safetensors(path);
  std::ifstream in(path, std::ios::binary);
  unsigned char head[2] = {};
  in.read(reinterpret_cast<char*>(head), 2);
  if (head[0] == 0x80 && head[1] <= 5) {
    throw input_error(path,
                      "legacy (non-zip) torch.save file: re-save it with a current torch.save "
                      "(zip format) or as .safetensors");
  }
  throw input_error(path, "not a checkpoint: neither a torch.save zip nor a .safetensors file");
}

NamedTensors read_state_dict(const std::string& path) {
  auto reader = open_state_dict(path);
  NamedTensors out;
  for (size_t i = 0; i < reader->tensors().size(); ++i) out.emplace_back(reader->tensors()[i].key, reader->load(i));
  return out;
}

void save_state_dict(const std::string& path, const NamedTensors& tensors) {
  if (ends_with(path, ".safetensors")) {
    save_safetensors(path, tensors);
  } else {
    save_torch_zip(path, tensors);
  }
}

std::string LoadReport::describe() const {
  std::ostringstream s;
  auto list = [&](const char* what, const std::vector<std::string>& keys) {
    if (keys.empty()) return;
    s << keys.size() << " " << what << " key(s):";
    for (const auto& k : keys) s << "\n  " << k;
    s << "\n";
  };
  list("missing", missing);
  list("unexpected", unexpected);
  list("shape-mismatched", mismatched);
  std::string text = s.str();
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

LoadReport load_state_dict(torch::nn::Module& module, const std::string& path, const LoadSettings& options) {
  auto reader = open_state_dict(path);
  const auto& infos = reader->tensors();

  // Module targets: parameters and buffers under their dotted names.
  std::unordered_map<std::string, torch::Tensor> targets;
  std::vector<std::string> target_order;
  for (const auto& p : module.named_parameters(/*recurse=*/true)) {
    targets.emplace(p.key(), p.value());
    target_order.push_back(p.key());
  }
  for (const auto& b : module.named_buffers(/*recurse=*/true)) {
    if (targets.emplace(b.key(), b.value()).second) target_order.push_back(b.key());
  }

  LoadReport report;
  std::vector<std::pair<size_t, torch::Tensor>> plan;  // file index -> target
  std::unordered_map<std::string, bool> seen;
  for (size_t i = 0; i < infos.size(); ++i) {
    const auto& info = infos[i];
    if (info.key.compare(0, options.prefix.size(), options.prefix) != 0) {
      ++report.ignored;
      continue;
    }
    const std::string name = info.key.substr(options.prefix.size());
    const auto it = targets.find(name);
    if (it == targets.end()) {
      report.unexpected.push_back(info.key);
      continue;
    }
    seen[name] = true;
    const auto& target = it->second;
    const bool float_ok = !target.is_floating_point() || c10::isFloatingType(info.dtype);
    if (target.sizes() != torch::IntArrayRef(info.shape) || !float_ok) {
      report.mismatched.push_back(info.key + ": file " + shape_str(info.shape) + " " + c10::toString(info.dtype) +
                                  " vs module " + shape_str(target.sizes()) + " " +
                                  c10::toString(target.scalar_type()));
      continue;
    }
    plan.emplace_back(i, target);
  }
  for (const auto& name : target_order) {
    if (!seen.count(name)) report.missing.push_back(options.prefix + name);
  }

  if (!report.clean()) {
    const std::string what =
        "state dict does not match the module (prefix '" + options.prefix + "'):\n" + report.describe();
    if (options.strict) throw input_error(path, what);
    spdlog::warn("{}: {}", path, what);
  }

  torch::NoGradGuard no_grad;
  for (const auto& [index, target] : plan) {
    auto t = reader->load(index);  // one stored tensor at a time
    auto dst = target;
    dst.copy_(t);
    ++report.loaded;
  }
  spdlog::info("{}: loaded {} tensors under '{}' ({} other keys ignored)", path, report.loaded, options.prefix,
               report.ignored);
  return report;
}

}  // namespace flexmap::io
