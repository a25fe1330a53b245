#pragma once
// Scoped OpenBLAS thread count. The attention core runs its many small per-head products in
// parallel over heads (one parallel region, parallel.h) with single-threaded BLAS calls inside, instead
// of 3 threaded BLAS/softmax regions per head: far fewer synchronisation points, which on a
// 2-core machine (and under load) costs more than the products themselves. Without OpenBLAS
// (MKL, CUDA builds) the guard is inactive and the caller keeps the serial loop.
namespace flexmap::model::vggt {

class ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

  // True when the process's BLAS is OpenBLAS and its thread count can be set.
  static bool available();

 private:
  int previous_ = 0;
  bool active_ = false;
};

}  // namespace flexmap::model::vggt
