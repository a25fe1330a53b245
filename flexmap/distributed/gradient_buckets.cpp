#include "flexmap/distributed/gradient_buckets.h"

#include <map>
#include <tuple>

namespace flexmap::dist {

GradientBuckets::GradientBuckets(std::vector<torch::Tensor> parameters, double bucket_mb)
    : parameters_(std::move(parameters)) {
  const auto limit = static_cast<int64_t>(bucket_mb * 1024 * 1024);
  // Open buckets by (device, dtype); a bucket is closed once it reaches the limit.
  std::map<std::pair<std::string, int>, size_t> open;
  std::vector<int64_t> filled;
  for (size_t i = 0; i < parameters_.size(); ++i) {
    const auto& p = parameters_[i];
    const auto key = std::make_pair(p.device().str(), static_cast<int>(p.scalar_type()));
    const int64_t nbytes = p.numel() * static_cast<int64_t>(p.element_size());
    auto it = open.find(key);
    if (it == open.end() || filled[it->second] >= limit) {
      buckets_.emplace_back();
      filled.push_back(0);
      it = open.insert_or_assign(key, buckets_.size() - 1).first;
    }
    buckets_[it->second].members.push_back(i);
    filled[it->second] += nbytes;
    bytes_ += nbytes;
  }
  for (size_t b = 0; b < buckets_.size(); ++b) {
    const auto& first = parameters_[buckets_[b].members.front()];
    int64_t numel = 0;
    for (const size_t i : buckets_[b].members) numel += parameters_[i].numel();
    buckets_[b].flat = torch::empty({numel}, first.options().requires_grad(false));
  }
}

void GradientBuckets::all_reduce(Communicator& comm) {
  torch::NoGradGuard no_grad;
  // Which parameters have a gradient on any rank: one without on every rank stays without (as
  // in one process, where AdamW then skips it), one with a gradient somewhere gets the sum.
  std::vector<torch::Tensor> defined = {torch::zeros({static_cast<int64_t>(parameters_.size())}, torch::kFloat32)};
  auto flags = defined[0].accessor<float, 1>();
  for (size_t i = 0; i < parameters_.size(); ++i) flags[static_cast<int64_t>(i)] = parameters_[i].grad().defined();
  comm.all_reduce_sum(defined, "the all-reduce of which gradients are defined");
  const auto anywhere = defined[0].accessor<float, 1>();
  for (size_t b = 0; b < buckets_.size(); ++b) {
    auto& bucket = buckets_[b];
    int64_t at = 0;
    for (const size_t i : bucket.members) {
      const auto& p = parameters_[i];
      auto slice = bucket.flat.narrow(0, at, p.numel());
      if (p.grad().defined()) {
        slice.copy_(p.grad().reshape({-1}));
      } else {
        slice.zero_();
      }
      at += p.numel();
    }
    std::vector<torch::Tensor> one = {bucket.flat};
    comm.all_reduce_sum(
        one, "the all-reduce of gradient bucket " + std::to_string(b + 1) + "/" + std::to_string(buckets_.size()));
    at = 0;
    for (const size_t i : bucket.members) {
      auto& p = parameters_[i];
      const auto slice = bucket.flat.narrow(0, at, p.numel()).view(p.sizes());
      if (p.grad().defined()) {
        p.mutable_grad().copy_(slice);
      } else if (anywhere[static_cast<int64_t>(i)] > 0) {
        p.mutable_grad() = slice.clone();
      }
      at += p.numel();
    }
  }
}

}  // namespace flexmap::dist
