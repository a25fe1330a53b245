#include "flexmap/model/vggt/activation_checkpoint.h"

#include "flexmap/core/error.h"

namespace flexmap::model::vggt {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct FnHolder : torch::CustomClassHolder {
  explicit FnHolder(TensorFn f) : fn(std::move(f)) {}
  TensorFn fn;
};

struct CheckpointFunction : public torch::autograd::Function<CheckpointFunction> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x, torch::TensorList params,
                               c10::intrusive_ptr<torch::CustomClassHolder> holder) {
    variable_list saved = {x};
    saved.insert(saved.end(), params.begin(), params.end());
    ctx->save_for_backward(saved);
    ctx->saved_data["fn"] = c10::IValue::make_capsule(holder);
    const auto& fn = static_cast<FnHolder*>(holder.get())->fn;
    return fn(x);  // Function::apply runs this with grad mode off
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto holder = ctx->saved_data["fn"].toCapsule();
    const auto& fn = static_cast<FnHolder*>(holder.get())->fn;
    const auto x = saved[0].detach().requires_grad_(true);
    torch::Tensor y;
    {
      torch::AutoGradMode enable(true);
      y = fn(x);
    }
    // Gradients for x and the parameters that need one; the others get an undefined tensor.
    variable_list inputs = {x};
    std::vector<size_t> where;  // position in the returned list (1 + param index)
    for (size_t i = 1; i < saved.size(); ++i) {
      if (saved[i].requires_grad()) {
        inputs.push_back(saved[i]);
        where.push_back(i);
      }
    }
    const auto grads = torch::autograd::grad({y}, inputs, {grad_outputs[0]}, /*retain_graph=*/false,
                                             /*create_graph=*/false, /*allow_unused=*/true);
    variable_list out(saved.size() + 1);  // x, params..., holder (not a tensor)
    if (ctx->needs_input_grad(0)) out[0] = grads[0];
    for (size_t j = 0; j < where.size(); ++j) out[where[j]] = grads[j + 1];
    return out;
  }
};

}  // namespace

torch::Tensor checkpoint(const TensorFn& fn, const torch::Tensor& x, const std::vector<torch::Tensor>& params) {
  if (!torch::GradMode::is_enabled()) return fn(x);
  c10::intrusive_ptr<torch::CustomClassHolder> holder = c10::make_intrusive<FnHolder>(fn);
  return CheckpointFunction::apply(x, torch::TensorList(params), holder);
}

}  // namespace flexmap::model::vggt
