#include "flexmap/model/layers/activation_checkpoint.h"

#include <algorithm>

#include "flexmap/core/error.h"
#include "flexmap/model/autocast.h"

namespace flexmap::model {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// The default generators a function of `inputs` draws from: the CPU's and, when an input is on a
// CUDA device, that device's.
std::vector<at::Generator> generators(const std::vector<torch::Tensor>& inputs) {
  std::vector<at::Generator> out = {at::globalContext().defaultGenerator(torch::kCPU)};
  for (const auto& x : inputs) {
    if (x.defined() && x.is_cuda()) {
      out.push_back(at::globalContext().defaultGenerator(x.device()));
      break;
    }
  }
  return out;
}

struct MultiHolder : torch::CustomClassHolder {
  MultiHolder(TensorsFn f, std::vector<bool> d) : fn(std::move(f)), defined(std::move(d)) {}
  TensorsFn fn;
  std::vector<bool> defined;              // per input of fn: passed (defined) or undefined
  std::vector<at::Generator> generators;  // and their states at forward
  std::vector<torch::Tensor> states;
  bool autocast = false;  // CUDA (bf16) autocast at forward (re-entered for the recomputation)
  // fn on the defined inputs `given`, the undefined ones put back in their places.
  torch::Tensor call(const variable_list& given) const {
    std::vector<torch::Tensor> all;
    size_t k = 0;
    for (const bool d : defined) all.push_back(d ? given[k++] : torch::Tensor());
    return fn(all);
  }
};

struct MultiCheckpointFunction : public torch::autograd::Function<MultiCheckpointFunction> {
  static torch::Tensor forward(AutogradContext* ctx, torch::TensorList inputs, torch::TensorList params,
                               c10::intrusive_ptr<torch::CustomClassHolder> holder) {
    variable_list saved(inputs.begin(), inputs.end());
    saved.insert(saved.end(), params.begin(), params.end());
    ctx->save_for_backward(saved);
    ctx->saved_data["fn"] = c10::IValue::make_capsule(holder);
    ctx->saved_data["num_inputs"] = static_cast<int64_t>(inputs.size());
    auto* h = static_cast<MultiHolder*>(holder.get());
    h->autocast = model::cuda_autocast_enabled();
    h->generators = generators(variable_list(inputs.begin(), inputs.end()));
    for (auto& g : h->generators) {
      std::lock_guard<std::mutex> lock(g.mutex());
      h->states.push_back(g.get_state());
    }
    return h->call(variable_list(inputs.begin(), inputs.end()));  // grad mode is off here
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto holder = ctx->saved_data["fn"].toCapsule();
    auto* h = static_cast<MultiHolder*>(holder.get());
    const auto n = static_cast<size_t>(ctx->saved_data["num_inputs"].toInt());
    variable_list given, wrt;
    std::vector<size_t> where;  // position of each wrt entry in the returned list
    for (size_t i = 0; i < n; ++i) {
      auto x = saved[i].detach();
      if (saved[i].requires_grad()) {
        x.requires_grad_(true);
        wrt.push_back(x);
        where.push_back(i);
      }
      given.push_back(x);
    }
    for (size_t i = n; i < saved.size(); ++i) {
      if (saved[i].requires_grad()) {
        wrt.push_back(saved[i]);
        where.push_back(i);
      }
    }
    // Recompute with the forward's random state, then put the current state back.
    std::vector<torch::Tensor> now;
    for (auto& g : h->generators) {
      std::lock_guard<std::mutex> lock(g.mutex());
      now.push_back(g.get_state());
    }
    for (size_t k = 0; k < h->generators.size(); ++k) {
      std::lock_guard<std::mutex> lock(h->generators[k].mutex());
      h->generators[k].set_state(h->states[k]);
    }
    torch::Tensor y;
    {
      torch::AutoGradMode enable(true);
      const model::CudaBf16Autocast autocast(h->autocast);
      y = h->call(given);
    }
    for (size_t k = 0; k < h->generators.size(); ++k) {
      std::lock_guard<std::mutex> lock(h->generators[k].mutex());
      h->generators[k].set_state(now[k]);
    }
    variable_list out(saved.size() + 1);  // inputs..., params..., holder (not a tensor)
    if (wrt.empty() || !y.requires_grad()) return out;
    const auto grads = torch::autograd::grad({y}, wrt, {grad_outputs[0]}, /*retain_graph=*/false,
                                             /*create_graph=*/false, /*allow_unused=*/true);
    for (size_t j = 0; j < where.size(); ++j) out[where[j]] = grads[j];
    return out;
  }
};

}  // namespace

torch::Tensor checkpoint(const TensorsFn& fn, const std::vector<torch::Tensor>& inputs,
                         const std::vector<torch::Tensor>& params) {
  if (!torch::GradMode::is_enabled()) return fn(inputs);
  std::vector<bool> defined;
  std::vector<torch::Tensor> given;
  for (const auto& x : inputs) {
    defined.push_back(x.defined());
    if (x.defined()) given.push_back(x);
  }
  // A parameter listed twice (a shared submodule) would get its gradient twice.
  std::vector<torch::Tensor> unique;
  for (const auto& p : params) {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const torch::Tensor& q) {
      return q.unsafeGetTensorImpl() == p.unsafeGetTensorImpl();
    });
    if (!seen) unique.push_back(p);
  }
  c10::intrusive_ptr<torch::CustomClassHolder> holder = c10::make_intrusive<MultiHolder>(fn, std::move(defined));
  return MultiCheckpointFunction::apply(torch::TensorList(given), torch::TensorList(unique), holder);
}

torch::Tensor checkpoint(const TensorFn& fn, const torch::Tensor& x, const std::vector<torch::Tensor>& params) {
  return checkpoint([fn](const std::vector<torch::Tensor>& in) { return fn(in[0]); }, {x}, params);
}

}  // namespace flexmap::model
