#pragma once
// Whether this thread is being traced into TorchScript (flexmap/deploy). The tracer records only
// ATen ops run on the tracing thread: the CPU fast paths (Eigen kernels on raw pointers, parallel
// regions whose ops run on other threads, out= buffers filled slice by slice) would be missing or
// frozen in the graph, so while tracing the model takes its plain ATen path.
#include <torch/csrc/jit/frontend/tracer.h>

namespace flexmap::model {

inline bool tracing() { return torch::jit::tracer::isTracing(); }

}  // namespace flexmap::model
