#pragma once
// Batched products of many small matrices on the CPU.
//
// libtorch's CPU bmm without MKL (Debian's OpenBLAS build) runs one addmm per matrix, each with
// three select views and a BLAS dispatch: ~3 us for a 20 x 16 x 20 product, serially (measured).
// The decoder's decoupled self-attention (S*Q*heads = 480 products of 20 x 16 x 20 per call for 6
// views) and the enhancer's window attention (648 of 25 x 16 x 25) made 24 000 such products per
// smoke training step. small_matmul runs them with Eigen in one parallel region (core/threading/parallel_chunks.h):
// 0.8 us each on one thread.
#include <torch/torch.h>

namespace flexmap::model {

// Products per matrix up to this many multiply-adds (n * k * m) run here; larger ones go to
// torch::matmul, whose BLAS kernels are faster there (108 products of 150 x 16 x 150: 3.8 ms
// against Eigen's 4.8 ms on one thread, measured).
constexpr int64_t kSmallMatmulMaxWork = 64 * 64 * 16;

// a [..., n, k] @ b [..., k, m] -> [..., n, m] (contiguous), differentiable in a and b. The leading
// dims must be equal (no broadcasting). CPU float / double with n * k * m <= kSmallMatmulMaxWork
// run the Eigen kernel; anything else (CUDA, other dtypes, larger matrices, a TorchScript trace) is
// torch::matmul.
torch::Tensor small_matmul(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace flexmap::model
