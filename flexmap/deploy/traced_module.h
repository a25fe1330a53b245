#pragma once
// Building a TorchScript module from a libtorch C++ module by tracing (no Python, no scripting of
// the model's code): the C++ module's parameters and buffers are registered, as the same tensors,
// in a torch::jit::Module whose submodules mirror the dotted names ("decoder.layers.0.weight" ->
// submodule decoder, its submodule layers, its submodule 0, attribute weight); a function run on
// example inputs is traced (torch::jit::tracer::trace with the module as `self`, so parameter reads
// become attribute reads of the module and stay parameters in the archive); the graph becomes a
// method. What tracing bakes in: every shape and loop count, every value read from a tensor on
// the host (ids, sizes), and the branch taken at each data-dependent `if`.
#include <functional>
#include <string>
#include <vector>

#include <torch/script.h>
#include <torch/torch.h>

namespace flexmap::deploy {

// A module of class `class_name` (a TorchScript qualified name, e.g. "__torch__.flexmap.FlexMapExport")
// holding `source`'s parameters and buffers under `prefix` (a submodule of that name; "" = the root).
torch::jit::Module mirror_module(const torch::nn::Module& source, const std::string& class_name,
                                 const std::string& prefix);

// Traces fn(inputs) -> outputs (tensors or tuples of tensors) with `module` as self and adds the
// graph as method `name`. fn must read parameters only through the tensors registered in `module`.
void add_traced_method(torch::jit::Module& module, const std::string& name, const std::vector<torch::Tensor>& inputs,
                       const std::function<torch::jit::Stack(const std::vector<torch::Tensor>&)>& fn);

}  // namespace flexmap::deploy
