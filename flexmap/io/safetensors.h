#pragma once
// `.safetensors` files: u64 little-endian header length N, an N-byte JSON header
// {"<key>": {"dtype": "F32", "shape": [..], "data_offsets": [begin, end]}, "__metadata__": {..}},
// then the raw little-endian tensor bytes (offsets relative to the end of the header).
// Parsed with nlohmann-json; tensors are read one at a time straight into their own memory.
#include <map>
#include <memory>
#include <string>

#include "flexmap/io/state_dict.h"

namespace flexmap::io {

// True when the first 8 bytes give a plausible header length followed by '{'.
bool is_safetensors_file(const std::string& path);

std::unique_ptr<StateDictReader> open_safetensors(const std::string& path);

// Writes tensors atomically (header padded with spaces to a multiple of 8 bytes, as the
// reference writer does), with optional string metadata.
void save_safetensors(const std::string& path, const NamedTensors& tensors,
                      const std::map<std::string, std::string>& metadata = {});

// "F32" <-> torch::kFloat32 etc. Throws flexmap::Error (kInput) for an unknown name.
torch::Dtype safetensors_dtype(const std::string& name, const std::string& context);
std::string safetensors_dtype_name(torch::Dtype dtype);

}  // namespace flexmap::io
