#include "flexmap/training/optimizer.h"

#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::training {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

bool is_no_decay(const std::string& name, const torch::Tensor& parameter) {
  if (parameter.dim() <= 1 || ends_with(name, "norm.weight")) return true;
  // The last two components: "<module>.<parameter>" (or the whole name when it has no dot).
  auto start = name.rfind('.');
  if (start != std::string::npos && start > 0) start = name.rfind('.', start - 1);
  const std::string tail = start == std::string::npos ? name : name.substr(start + 1);
  return tail.find("embed") != std::string::npos || tail.find("token") != std::string::npos;
}

ParamGroups split_parameters(const torch::nn::Module& module) {
  ParamGroups groups;
  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    const auto& p = item.value();
    if (!p.requires_grad()) continue;
    if (is_no_decay(item.key(), p)) {
      groups.no_decay.push_back(p);
      groups.no_decay_names.push_back(item.key());
    } else {
      groups.decay.push_back(p);
      groups.decay_names.push_back(item.key());
    }
  }
  return groups;
}

std::unique_ptr<torch::optim::AdamW> make_optimizer(const torch::nn::Module& module, const OptimizerOptions& o) {
  const auto& b = o.betas();
  if (b.size() != 2 || !(b[0] >= 0 && b[0] < 1) || !(b[1] >= 0 && b[1] < 1))
    throw config_error("", "train.optimizer.betas", "must be [beta1, beta2], each in [0, 1)");
  if (!(o.lr() > 0) || !(o.weight_decay() >= 0))
    throw config_error("", "train.optimizer", "lr must be > 0 and weight_decay >= 0");
  auto groups = split_parameters(module);
  const auto defaults =
      torch::optim::AdamWOptions(o.lr()).betas({b[0], b[1]}).eps(o.eps()).weight_decay(o.weight_decay());
  std::vector<torch::optim::OptimizerParamGroup> param_groups;
  param_groups.emplace_back(groups.decay, std::make_unique<torch::optim::AdamWOptions>(defaults));
  auto no_decay = defaults;
  no_decay.weight_decay(0.0);
  param_groups.emplace_back(groups.no_decay, std::make_unique<torch::optim::AdamWOptions>(no_decay));
  return std::make_unique<torch::optim::AdamW>(std::move(param_groups), defaults);
}

double clip_gradients(const std::vector<torch::Tensor>& parameters, double max_norm) {
  if (max_norm > 0) return torch::nn::utils::clip_grad_norm_(parameters, max_norm);
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> norms;
  for (const auto& p : parameters)
    if (p.grad().defined()) norms.push_back(p.grad().detach().to(torch::kFloat32).norm());
  if (norms.empty()) return 0.0;
  return torch::stack(norms).norm().item<double>();
}

double clip_gradients(torch::optim::Optimizer& optimizer, double max_norm) {
  std::vector<torch::Tensor> parameters;
  for (const auto& group : optimizer.param_groups())
    parameters.insert(parameters.end(), group.params().begin(), group.params().end());
  return clip_gradients(parameters, max_norm);
}

}  // namespace flexmap::training
