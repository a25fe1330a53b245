#pragma once
// Bucketed all-reduce of gradients after backward (what PyTorch's DDP does, without its C++
// Reducer, which Debian's libtorch cannot link): the trainable parameters are grouped, in order,
// into buckets of about dist.bucket_mb per (device, dtype); each bucket's gradients are copied into
// one flat buffer, summed over ranks in one collective and copied back. A parameter without a
// gradient on this rank takes part as zeros, so every rank sends the same layout; one without a
// gradient on every rank keeps none (a small collective of flags says which), as in one process.
//
// The trainer weights each rank's loss by its share of the step's views, so the sum over ranks
// is the gradient of the global batch (docs/distributed.md).
#include <cstdint>
#include <memory>
#include <vector>

#include <torch/torch.h>

#include "flexmap/distributed/communicator.h"

namespace flexmap::dist {

class GradientBuckets {
 public:
  GradientBuckets(std::vector<torch::Tensor> parameters, double bucket_mb);

  // Sums every parameter's .grad over the ranks in place.
  void all_reduce(Communicator& comm);

  int64_t num_buckets() const { return static_cast<int64_t>(buckets_.size()); }
  int64_t bytes() const { return bytes_; }  // sent per all_reduce (before the backend's own copies)

 private:
  struct Bucket {
    std::vector<size_t> members;  // indices into parameters_
    torch::Tensor flat;           // [sum of numel] on the parameters' device and dtype
  };
  std::vector<torch::Tensor> parameters_;
  std::vector<Bucket> buckets_;
  int64_t bytes_ = 0;
};

}  // namespace flexmap::dist
