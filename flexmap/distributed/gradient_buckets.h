#pragma once
// Bucketed all-reduce of gradients (what PyTorch's DDP does, without its C++ Reducer, which
// Debian's libtorch cannot link): the trainable parameters are grouped, in reverse order (about
// the order backward produces their gradients), into buckets of about dist.bucket_mb per (device,
// dtype); each bucket's gradients are copied into one flat buffer, summed over ranks in one
// collective and copied back. A parameter without a gradient on this rank takes part as zeros, so
// every rank sends the same layout; one without a gradient on every rank keeps none (a small
// collective of flags says which), as in one process.
//
// Two ways to run it (the sums are the same, bit for bit):
// - after backward: all_reduce() copies and reduces every bucket (the trainer's way);
// - overlapped (overlap = true): arm() before backward; a hook on each parameter then copies its
//   gradient into its bucket as backward produces it, and a bucket whose gradients are all there
//   starts its all-reduce at once, on the backend's threads, while backward goes on. all_reduce()
//   after backward starts what is left, waits and copies back. Buckets start in bucket order only,
//   so every rank starts the same collectives in the same order whatever its data. Measured in
//   docs/experiments/overlap.md.
//
// The trainer weights each rank's loss by its share of the step's views, so the sum over ranks
// is the gradient of the global batch (docs/distributed.md).
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <torch/torch.h>

#include "flexmap/distributed/communicator.h"

namespace flexmap::dist {

class GradientBuckets {
 public:
  // world_size 1 (a local communicator): nothing to sum, so no buckets and no hooks; arm() and
  // all_reduce() return at once and the gradients stay as backward left them.
  GradientBuckets(std::vector<torch::Tensor> parameters, double bucket_mb, bool overlap, int world_size);
  ~GradientBuckets();  // removes the hooks
  GradientBuckets(const GradientBuckets&) = delete;
  GradientBuckets& operator=(const GradientBuckets&) = delete;

  // Overlap only (a no-op otherwise): the next backward's gradients start their buckets' all-reduce.
  void arm(Communicator& comm);
  // Sums every parameter's .grad over the ranks in place (after backward).
  void all_reduce(Communicator& comm);

  int64_t num_buckets() const { return static_cast<int64_t>(buckets_.size()); }
  int64_t bytes() const { return bytes_; }  // sent per all_reduce (before the backend's own copies)
  // Overlap: how many buckets had started before backward returned, in the last all_reduce().
  int64_t started_during_backward() const { return started_early_; }

 private:
  struct Bucket {
    std::vector<size_t> members;  // indices into parameters_
    torch::Tensor flat;           // [sum of numel] on the parameters' device and dtype
    int64_t ready = 0;            // overlap: members whose gradient is in `flat`
  };
  struct Slot {
    size_t bucket = 0;
    int64_t offset = 0;  // into the bucket's flat buffer
  };
  torch::Tensor slice(size_t i);  // parameter i's part of its bucket, flat
  void on_gradient(size_t i, const torch::Tensor& grad);
  void start_ready_buckets();  // in bucket order, while the next one is complete
  void start_bucket(size_t b);
  void reset();

  std::vector<torch::Tensor> parameters_;
  std::vector<Bucket> buckets_;
  std::vector<Slot> slots_;  // per parameter
  int64_t bytes_ = 0;
  bool overlap_ = false;
  std::vector<unsigned> hooks_;  // per parameter, when overlapping

  std::mutex mutex_;  // hooks may run on autograd's device threads
  Communicator* armed_ = nullptr;
  std::vector<char> got_;                       // per parameter: its gradient is in its bucket
  size_t next_ = 0;                             // the next bucket to start
  std::vector<Communicator::Pending> pending_;  // per started bucket, in order
  int64_t started_early_ = 0;
};

}  // namespace flexmap::dist
