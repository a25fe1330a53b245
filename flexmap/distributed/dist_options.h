#pragma once
// Options of multi-process training and evaluation (YAML node `dist`, docs/distributed.md). The
// process layout (rank, world size, where to meet) comes from the launcher's environment
// (environment.h), never from the config: the same config runs on 1 or N processes.
#include <cstdint>
#include <string>

#include <torch/arg.h>

#include "flexmap/core/config_fields.h"

namespace flexmap::dist {

struct DistOptions {
  // "auto": NCCL when run.device is CUDA (and the build has it), Gloo on the CPU; "gloo" also
  // runs CUDA training through host copies; "nccl" requires CUDA.
  TORCH_ARG(std::string, backend) = "auto";
  // Every collective (all-reduce, barrier, gather) fails after this long: a rank that died or
  // hangs stops the others with an error instead of a hang. A checkpoint write and an evaluation
  // happen between barriers, so this must exceed the longest of them (PyTorch's default: 30 min).
  TORCH_ARG(double, timeout_s) = 1800;
  // Meeting at the TCP store: every rank must have arrived within this long.
  TORCH_ARG(double, init_timeout_s) = 300;
  // Gradients are all-reduced in buckets of about this size (PyTorch DDP's default: 25 MB).
  TORCH_ARG(double, bucket_mb) = 25;
  // Start each bucket's all-reduce during backward, as soon as its gradients are there (PyTorch
  // DDP's way); false: after backward. The sums are the same bit for bit; overlap hid 29 % of the
  // paper model's all-reduce on 2 CPU processes (docs/experiments/overlap.md).
  TORCH_ARG(bool, overlap) = true;

 public:
  template <class V> void visit(V& v) {
    FLEXMAP_FIELDS(v, backend, timeout_s, init_timeout_s, bucket_mb, overlap)
    check_choice(v, "backend", backend(), {"auto", "gloo", "nccl"});
    v.check(timeout_s() > 0, "timeout_s", "must be > 0");
    v.check(init_timeout_s() > 0, "init_timeout_s", "must be > 0");
    v.check(bucket_mb() > 0, "bucket_mb", "must be > 0");
  }
};

}  // namespace flexmap::dist
