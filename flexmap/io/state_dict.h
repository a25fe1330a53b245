#pragma once
// State-dict I/O: reading and writing named tensors in the two formats the official checkpoints
// use — `torch.save` zip files (model.pt) and `.safetensors` — and loading them into a module.
// Readers are lazy: opening a file parses only its index (pickle or JSON header); each tensor is
// read when asked for, so loading a 5 GB checkpoint into a module holds at most one stored tensor
// beside the module's own parameters.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <torch/types.h>

namespace torch::nn {
class Module;
}

namespace flexmap::io {

// One stored tensor, as listed in a file's index.
struct TensorInfo {
  std::string key;
  torch::Dtype dtype = torch::kFloat32;
  std::vector<int64_t> shape;
};

// A lazily read state dict. Not thread-safe.
class StateDictReader {
 public:
  virtual ~StateDictReader() = default;
  // Every tensor of the file, in file order.
  virtual const std::vector<TensorInfo>& tensors() const = 0;
  // Reads tensor `index` of tensors() into a fresh contiguous CPU tensor of its stored dtype.
  virtual torch::Tensor load(size_t index) = 0;
  virtual const std::string& path() const = 0;
};

// Opens a `torch.save` zip file or a `.safetensors` file (told apart by their first bytes).
// Throws flexmap::Error (kInput) naming `path` for a missing, truncated or non-checkpoint file.
std::unique_ptr<StateDictReader> open_state_dict(const std::string& path);

using NamedTensors = std::vector<std::pair<std::string, torch::Tensor>>;

// Reads every tensor of a state-dict file (small files: fixtures, test outputs).
NamedTensors read_state_dict(const std::string& path);

// Writes `tensors` atomically: `.safetensors` when `path` ends so, else a `torch.save` zip that
// Python's torch.load reads. Tensors are written from their own memory (CPU, any layout).
void save_state_dict(const std::string& path, const NamedTensors& tensors);

struct LoadSettings {
  std::string prefix;  // file keys "<prefix><module key>" map onto the module; others are ignored
  bool strict = true;  // strict: any missing/unexpected/mismatched key throws before loading
};

struct LoadReport {
  int64_t loaded = 0;                   // parameters and buffers copied
  int64_t ignored = 0;                  // file keys outside `prefix` (other heads)
  std::vector<std::string> missing;     // module keys absent from the file
  std::vector<std::string> unexpected;  // file keys under `prefix` the module does not have
  std::vector<std::string> mismatched;  // "key: file [..] float vs module [..] float"
  bool clean() const { return missing.empty() && unexpected.empty() && mismatched.empty(); }
  // Every problem, one per line (empty when clean).
  std::string describe() const;
};

// Copies the file's tensors into the module's parameters and buffers (converting the stored
// fp32/fp16/bf16 to each parameter's dtype, keeping its device and requires_grad). Strict mode
// throws flexmap::Error (kInput) listing every missing, unexpected and shape-mismatched key;
// non-strict mode logs them and loads what matches.
LoadReport load_state_dict(torch::nn::Module& module, const std::string& path, const LoadSettings& options);

// Element size of the stored dtypes this project reads and writes.
int64_t dtype_size(torch::Dtype dtype);

}  // namespace flexmap::io
