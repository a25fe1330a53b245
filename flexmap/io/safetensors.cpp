#include "flexmap/io/safetensors.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"

namespace flexmap::io {
namespace {

constexpr uint64_t kMaxHeader = 100ull << 20;  // the reference implementation's limit (100 MB)

struct Entry {
  uint64_t begin = 0, end = 0;  // relative to the data section
};

class SafetensorsReader final : public StateDictReader {
 public:
  explicit SafetensorsReader(std::string path) : path_(std::move(path)), in_(path_, std::ios::binary) {
    if (!in_) throw input_error(path_, "cannot open file");
    const uint64_t file_size = std::filesystem::file_size(path_);
    uint64_t header_size = 0;
    if (!in_.read(reinterpret_cast<char*>(&header_size), 8))
      throw input_error(path_, "truncated safetensors file (no header length)");
    if (header_size > kMaxHeader || 8 + header_size > file_size) {
      throw input_error(path_,
                        "safetensors header length " + std::to_string(header_size) + " exceeds the file (truncated?)");
    }
    std::string header(header_size, '\0');
    in_.read(header.data(), static_cast<std::streamsize>(header_size));
    data_start_ = 8 + header_size;
    const uint64_t data_size = file_size - data_start_;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(header);
    } catch (const nlohmann::json::exception& e) {
      throw input_error(path_, std::string("safetensors header is not valid JSON: ") + e.what());
    }
    if (!j.is_object()) throw input_error(path_, "safetensors header is not a JSON object");
    for (const auto& [key, v] : j.items()) {
      if (key == "__metadata__") continue;
      const std::string ctx = path_ + ": " + key;
      try {
        TensorInfo info;
        info.key = key;
        info.dtype = safetensors_dtype(v.at("dtype").get<std::string>(), ctx);
        info.shape = v.at("shape").get<std::vector<int64_t>>();
        const auto offsets = v.at("data_offsets").get<std::vector<uint64_t>>();
        if (offsets.size() != 2 || offsets[0] > offsets[1]) throw input_error(ctx, "bad data_offsets");
        int64_t numel = 1;
        for (const auto d : info.shape) {
          if (d < 0) throw input_error(ctx, "negative dimension");
          numel *= d;
        }
        if (offsets[1] - offsets[0] != static_cast<uint64_t>(numel * dtype_size(info.dtype))) {
          throw input_error(ctx, "data_offsets do not match shape and dtype");
        }
        if (offsets[1] > data_size) throw input_error(ctx, "data lies past the end of the file (truncated?)");
        infos_.push_back(std::move(info));
        entries_.push_back({offsets[0], offsets[1]});
      } catch (const nlohmann::json::exception& e) {
        throw input_error(ctx, std::string("malformed safetensors entry: ") + e.what());
      }
    }
    // JSON objects are unordered: keep the file's data order, as the writer laid the tensors out.
    std::vector<size_t> order(infos_.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return entries_[a].begin < entries_[b].begin; });
    std::vector<TensorInfo> infos;
    std::vector<Entry> entries;
    for (const auto i : order) {
      infos.push_back(std::move(infos_[i]));
      entries.push_back(entries_[i]);
    }
    infos_ = std::move(infos);
    entries_ = std::move(entries);
  }

  const std::vector<TensorInfo>& tensors() const override { return infos_; }
  const std::string& path() const override { return path_; }

  torch::Tensor load(size_t index) override {
    if (index >= infos_.size()) throw runtime_error(path_, "tensor index out of range");
    const auto& info = infos_[index];
    auto t = torch::empty(info.shape, torch::TensorOptions(info.dtype));
    const uint64_t n = entries_[index].end - entries_[index].begin;
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(data_start_ + entries_[index].begin));
    if (!in_.read(static_cast<char*>(t.data_ptr()), static_cast<std::streamsize>(n))) {
      throw input_error(path_, info.key + ": cannot read tensor data (truncated file?)");
    }
    return t;
  }

 private:
  std::string path_;
  std::ifstream in_;
  uint64_t data_start_ = 0;
  std::vector<TensorInfo> infos_;
  std::vector<Entry> entries_;
};

}  // namespace

torch::Dtype safetensors_dtype(const std::string& name, const std::string& context) {
  if (name == "F32") return torch::kFloat32;
  if (name == "F16") return torch::kFloat16;
  if (name == "BF16") return torch::kBFloat16;
  if (name == "F64") return torch::kFloat64;
  if (name == "I64") return torch::kInt64;
  if (name == "I32") return torch::kInt32;
  if (name == "I16") return torch::kInt16;
  if (name == "I8") return torch::kInt8;
  if (name == "U8") return torch::kUInt8;
  if (name == "BOOL") return torch::kBool;
  throw input_error(context, "unsupported safetensors dtype '" + name + "'");
}

std::string safetensors_dtype_name(torch::Dtype dtype) {
  switch (dtype) {
    case torch::kFloat32:
      return "F32";
    case torch::kFloat16:
      return "F16";
    case torch::kBFloat16:
      return "BF16";
    case torch::kFloat64:
      return "F64";
    case torch::kInt64:
      return "I64";
    case torch::kInt32:
      return "I32";
    case torch::kInt16:
      return "I16";
    case torch::kInt8:
      return "I8";
    case torch::kUInt8:
      return "U8";
    case torch::kBool:
      return "BOOL";
    default:
      throw runtime_error("safetensors", std::string("unsupported dtype ") + c10::toString(dtype));
  }
}

bool is_safetensors_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  uint64_t n = 0;
  char first = 0;
  if (!in.read(reinterpret_cast<char*>(&n), 8) || !in.read(&first, 1)) return false;
  return n >= 2 && n <= kMaxHeader && first == '{';
}

std::unique_ptr<StateDictReader> open_safetensors(const std::string& path) {
  return std::make_unique<SafetensorsReader>(path);
}

void save_safetensors(const std::string& path, const NamedTensors& tensors,
                      const std::map<std::string, std::string>& metadata) {
  nlohmann::json header = nlohmann::json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  for (const auto& [key, t] : tensors) {
    if (key == "__metadata__" || header.contains(key))
      throw runtime_error(path, "duplicate or reserved key '" + key + "'");
    const uint64_t bytes = static_cast<uint64_t>(t.numel() * t.element_size());
    header[key] = {{"dtype", safetensors_dtype_name(t.scalar_type())},
                   {"shape", t.sizes().vec()},
                   {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  write_file_atomic(path, [&](std::ostream& out) {
    const uint64_t n = text.size();
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    for (const auto& kv : tensors) {
      const auto t = kv.second.cpu().contiguous();
      out.write(static_cast<const char*>(t.data_ptr()), static_cast<std::streamsize>(t.numel() * t.element_size()));
    }
  });
}

}  // namespace flexmap::io
