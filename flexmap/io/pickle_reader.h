#pragma once
// A minimal unpickler for the data.pkl of a `torch.save` zip file: the subset of pickle protocols
// 2-4 that torch.save emits for a state dict (dict / collections.OrderedDict roots, tuples,
// _rebuild_tensor_v2, _rebuild_parameter, persistent storage ids, memo, SETITEM and SETITEMS).
// It returns where each tensor lives; the storage bytes are read separately (torch_zip.cpp).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <torch/types.h>

namespace flexmap::io {

struct StorageRef {
  std::string key;
  torch::Dtype dtype = torch::kFloat32;
  int64_t numel = 0;
};

struct TensorRef {
  StorageRef storage;
  int64_t offset = 0;
  std::vector<int64_t> sizes, strides;
};

// The str -> tensor entries of the pickled root dict, in order (other values are skipped).
// Throws flexmap::Error (kInput) naming `context` for a malformed or unsupported pickle.
std::vector<std::pair<std::string, TensorRef>> parse_state_dict_pickle(const char* data, size_t size,
                                                                       const std::string& context);

}  // namespace flexmap::io
