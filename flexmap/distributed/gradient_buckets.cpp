#include "flexmap/distributed/gradient_buckets.h"

#include "flexmap/core/error.h"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

namespace flexmap::dist {

GradientBuckets::GradientBuckets(std::vector<torch::Tensor> parameters, double bucket_mb, bool overlap, int world_size)
    // One rank: nothing to sum, so no parameter takes part (no buckets, no hooks).
    : parameters_(world_size == 1 ? std::vector<torch::Tensor>{} : std::move(parameters)),
      slots_(parameters_.size()),
      overlap_(overlap && world_size > 1),
      got_(parameters_.size(), 0) {
  const auto limit = static_cast<int64_t>(bucket_mb * 1024 * 1024);
  // Open buckets by (device, dtype); a bucket is closed once it reaches the limit. Reverse order:
  // the last parameters (the heads) get their gradients first.
  std::map<std::pair<std::string, int>, size_t> open;
  std::vector<int64_t> filled;
  for (size_t k = parameters_.size(); k-- > 0;) {
    const auto& p = parameters_[k];
    const auto key = std::make_pair(p.device().str(), static_cast<int>(p.scalar_type()));
    const int64_t nbytes = p.numel() * static_cast<int64_t>(p.element_size());
    auto it = open.find(key);
    if (it == open.end() || filled[it->second] >= limit) {
      buckets_.emplace_back();
      filled.push_back(0);
      it = open.insert_or_assign(key, buckets_.size() - 1).first;
    }
    buckets_[it->second].members.push_back(k);
    filled[it->second] += nbytes;
    bytes_ += nbytes;
  }
  for (size_t b = 0; b < buckets_.size(); ++b) {
    const auto& first = parameters_[buckets_[b].members.front()];
    int64_t numel = 0;
    for (const size_t i : buckets_[b].members) {
      slots_[i] = {b, numel};
      numel += parameters_[i].numel();
    }
    buckets_[b].flat = torch::empty({numel}, first.options().requires_grad(false));
  }
  if (overlap_) {
    for (size_t i = 0; i < parameters_.size(); ++i) {
      hooks_.push_back(parameters_[i].register_hook([this, i](const torch::Tensor& grad) { on_gradient(i, grad); }));
    }
  }
}

GradientBuckets::~GradientBuckets() {
  for (size_t i = 0; i < hooks_.size(); ++i) parameters_[i].remove_hook(hooks_[i]);
}

torch::Tensor GradientBuckets::slice(size_t i) {
  const auto& s = slots_[i];
  return buckets_[s.bucket].flat.narrow(0, s.offset, parameters_[i].numel());
}

void GradientBuckets::arm(Communicator& comm) {
  if (!overlap_) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  reset();
  armed_ = &comm;
}

void GradientBuckets::reset() {
  for (auto& b : buckets_) b.ready = 0;
  std::fill(got_.begin(), got_.end(), 0);
  next_ = 0;
  pending_.clear();
  armed_ = nullptr;
}

// Backward's gradient of parameter i, before it is added to .grad (a leaf's hook runs once per
// backward, with the sum of every use).
void GradientBuckets::on_gradient(size_t i, const torch::Tensor& grad) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (armed_ == nullptr || got_[i]) return;
  torch::NoGradGuard no_grad;
  auto s = slice(i);
  const auto& before = parameters_[i].grad();  // what .grad will add the gradient to
  if (before.defined()) {
    torch::add_out(s, before.reshape({-1}), grad.reshape({-1}));
  } else {
    s.copy_(grad.reshape({-1}));
  }
  got_[i] = 1;
  ++buckets_[slots_[i].bucket].ready;
  start_ready_buckets();
}

void GradientBuckets::start_ready_buckets() {
  while (next_ < buckets_.size() && buckets_[next_].ready == static_cast<int64_t>(buckets_[next_].members.size())) {
    start_bucket(next_++);
  }
}

void GradientBuckets::start_bucket(size_t b) {
  pending_.push_back(armed_->start_all_reduce_sum(
      buckets_[b].flat,
      "the all-reduce of gradient bucket " + std::to_string(b + 1) + "/" + std::to_string(buckets_.size())));
}

void GradientBuckets::all_reduce(Communicator& comm) {
  if (parameters_.empty()) return;  // one rank (or nothing trainable)
  torch::NoGradGuard no_grad;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (overlap_ && armed_ != &comm) {
    throw runtime_error(comm.env().describe(), "gradient buckets: all_reduce() without arm() before backward");
  }
  // Which parameters have a gradient on any rank: one without on every rank stays without (as
  // in one process, where AdamW then skips it), one with a gradient somewhere gets the sum.
  std::vector<torch::Tensor> defined = {torch::zeros({static_cast<int64_t>(parameters_.size())}, torch::kFloat32)};
  auto flags = defined[0].accessor<float, 1>();
  for (size_t i = 0; i < parameters_.size(); ++i) flags[static_cast<int64_t>(i)] = parameters_[i].grad().defined();
  // Each bucket's gradients into its buffer (overlap: the ones backward has not delivered).
  auto fill = [&](size_t b) {
    for (const size_t i : buckets_[b].members) {
      if (got_[i]) continue;
      const auto& g = parameters_[i].grad();
      if (g.defined()) {
        slice(i).copy_(g.reshape({-1}));
      } else {
        slice(i).zero_();
      }
    }
  };
  // After the flags' all-reduce: anywhere[i] > 0 when some rank has a gradient for parameter i.
  auto copy_back = [&](size_t b, const float* anywhere) {
    for (const size_t i : buckets_[b].members) {
      auto& p = parameters_[i];
      const auto s = slice(i).view(p.sizes());
      if (p.grad().defined()) {
        p.mutable_grad().copy_(s);
      } else if (anywhere[i] > 0) {
        p.mutable_grad() = s.clone();
      }
    }
  };
  if (!overlap_) {
    comm.all_reduce_sum(defined, "the all-reduce of which gradients are defined");
    for (size_t b = 0; b < buckets_.size(); ++b) {
      fill(b);
      std::vector<torch::Tensor> one = {buckets_[b].flat};
      comm.all_reduce_sum(
          one, "the all-reduce of gradient bucket " + std::to_string(b + 1) + "/" + std::to_string(buckets_.size()));
      copy_back(b, defined[0].data_ptr<float>());
    }
    return;
  }
  // Overlapped: the rest of the buckets in order, then the flags (the same sequence on every rank).
  struct Disarm {
    GradientBuckets* self;
    ~Disarm() { self->reset(); }
  } disarm{this};
  started_early_ = static_cast<int64_t>(next_);
  for (; next_ < buckets_.size(); ++next_) {
    fill(next_);
    start_bucket(next_);
  }
  comm.all_reduce_sum(defined, "the all-reduce of which gradients are defined");
  for (size_t b = 0; b < buckets_.size(); ++b) {
    pending_[b].wait();
    copy_back(b, defined[0].data_ptr<float>());
  }
}

}  // namespace flexmap::dist
