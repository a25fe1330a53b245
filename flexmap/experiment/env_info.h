#pragma once
// What the process runs on: library versions, threads, devices, which BLAS and malloc are loaded,
// and the machine's measured fp32 matrix-product rate (the roof benchmarks compare against).
#include <cstdint>
#include <string>
#include <vector>

namespace flexmap::experiment {

// True when tcmalloc is the process allocator.
bool tcmalloc_loaded();

struct EnvReport {
  std::vector<std::pair<std::string, std::string>> rows;  // label -> value, in print order
  std::vector<std::string> warnings;
};
EnvReport collect_env_report(bool measure_matmul);

// fp32 GFLOP/s of an n x n x n matrix product, best of repeats over at least `min_seconds`.
double measure_matmul_gflops(int64_t n = 2048, double min_seconds = 1.0);

// The same on a device ("cpu", "cuda", "cuda:1") in float32 or bfloat16 (`bf16`), TFLOP/s: the
// roof of a GPU benchmark. The device is synchronised around each product.
double measure_device_matmul_tflops(const std::string& device, bool bf16, int64_t n = 8192, double min_seconds = 1.0);

// The CUDA caching allocator's peak of allocated bytes on a device since the last reset, MiB;
// -1 when libtorch was built without CUDA or the device is not a CUDA one.
double cuda_peak_mib(const std::string& device);
void reset_cuda_peak(const std::string& device);

}  // namespace flexmap::experiment
