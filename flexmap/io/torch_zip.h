#pragma once
// `torch.save` zip files (the format of the official VGGT model.pt): a zip archive holding
// `<archive>/data.pkl` (a protocol-2 pickle of the state dict whose tensors refer to storages by
// persistent id) and one record `<archive>/data/<key>` per storage.
//
// libtorch's own torch::pickle_load needs the whole file in memory, rejects the SETITEM opcode
// (Python writes it for a dict of exactly one item, or a last batch of one), and materialises every
// tensor at once. This reader runs a small unpickler over data.pkl only (the subset torch.save
// emits: dicts, OrderedDict, tuples, _rebuild_tensor_v2, _rebuild_parameter) and reads each
// storage record when its tensor is asked for.
#include <memory>
#include <string>

#include "flexmap/io/state_dict.h"

namespace flexmap::io {

// True when the file starts with the zip signature.
bool is_zip_file(const std::string& path);

std::unique_ptr<StateDictReader> open_torch_zip(const std::string& path);

// Writes a torch.save-compatible zip (SETITEMS batches of 1000 as Python's pickler writes them)
// atomically, streaming each tensor's bytes. The root is a plain dict, which both torch.load and
// torch::pickle_load read; `ordered_dict` writes a collections.OrderedDict root instead, as
// Python's torch.save(model.state_dict()) does (torch::pickle_load turns that root into None;
// this reader handles both).
void save_torch_zip(const std::string& path, const NamedTensors& tensors, bool ordered_dict = false);

}  // namespace flexmap::io
