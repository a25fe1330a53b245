#include "flexmap/deploy/traced_module.h"

#include <map>
#include <memory>

#include <torch/csrc/jit/frontend/tracer.h>

#include "flexmap/core/error.h"

namespace flexmap::deploy {

namespace {

// "a.b.c" -> {"a", "b", "c"}
std::vector<std::string> split_name(const std::string& name) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t dot; (dot = name.find('.', start)) != std::string::npos; start = dot + 1) {
    parts.push_back(name.substr(start, dot - start));
  }
  parts.push_back(name.substr(start));
  return parts;
}

}  // namespace

torch::jit::Module mirror_module(const torch::nn::Module& source, const std::string& class_name,
                                 const std::string& prefix) {
  auto cu = std::make_shared<torch::jit::CompilationUnit>();
  torch::jit::Module root(c10::QualifiedName(class_name), cu, /*shouldMangle=*/true);
  std::map<std::string, torch::jit::Module> modules;  // dotted path -> mirrored submodule
  modules.emplace("", root);
  // The submodule at `path` (created, with its parents, on first use).
  std::function<torch::jit::Module(const std::vector<std::string>&, size_t)> module_at =
      [&](const std::vector<std::string>& parts, size_t depth) {
        std::string path;
        for (size_t i = 0; i < depth; ++i) path += (i ? "." : "") + parts[i];
        const auto it = modules.find(path);
        if (it != modules.end()) return it->second;
        torch::jit::Module parent = module_at(parts, depth - 1);
        torch::jit::Module child(c10::QualifiedName("__torch__.flexmap.Submodule"), cu, /*shouldMangle=*/true);
        parent.register_module(parts[depth - 1], child);
        modules.emplace(path, child);
        return child;
      };
  auto add = [&](const std::string& name, const torch::Tensor& tensor, bool is_buffer) {
    if (!tensor.defined()) return;  // an optional tensor left empty (e.g. a bias not built)
    std::vector<std::string> parts = split_name(prefix.empty() ? name : prefix + "." + name);
    const std::string leaf = parts.back();
    torch::jit::Module owner = module_at(parts, parts.size() - 1);
    owner.register_parameter(leaf, tensor, is_buffer);
  };
  for (const auto& p : source.named_parameters(/*recurse=*/true)) add(p.key(), p.value(), false);
  for (const auto& b : source.named_buffers(/*recurse=*/true)) add(b.key(), b.value(), true);
  return root;
}

void add_traced_method(torch::jit::Module& module, const std::string& name, const std::vector<torch::Tensor>& inputs,
                       const std::function<torch::jit::Stack(const std::vector<torch::Tensor>&)>& fn) {
  torch::jit::Stack stack(inputs.begin(), inputs.end());
  auto traced = [&fn](torch::jit::Stack in) {
    std::vector<torch::Tensor> tensors;
    for (const auto& v : in) tensors.push_back(v.toTensor());
    return fn(tensors);
  };
  std::shared_ptr<torch::jit::Graph> graph;
  try {
    auto result = torch::jit::tracer::trace(
        std::move(stack), traced, [](const torch::autograd::Variable&) { return std::string(); },
        /*strict=*/true, /*force_outplace=*/false, &module);
    graph = result.first->graph;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw runtime_error("export: tracing " + name, e.what());
  }
  auto* function =
      module._ivalue()->compilation_unit()->create_function(c10::QualifiedName(*module.type()->name(), name), graph);
  module.type()->addMethod(function);
}

}  // namespace flexmap::deploy
