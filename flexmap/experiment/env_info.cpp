#include "flexmap/experiment/env_info.h"

#include <dlfcn.h>

#include <chrono>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <thread>

#include <geos_c.h>
#include <spdlog/version.h>
#include <torch/torch.h>
#include <opencv2/core/version.hpp>

#if defined(FLEXMAP_WITH_CUDA)
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif
#include <torch/cuda.h>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/blas.h"

namespace flexmap::experiment {

namespace {

bool contains(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

}  // namespace

bool tcmalloc_loaded() {
  if (::dlsym(RTLD_DEFAULT, "tc_malloc") != nullptr) return true;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (contains(line, "libtcmalloc")) return true;
  }
  return false;
}

double measure_matmul_gflops(int64_t n, double min_seconds) {
  torch::NoGradGuard no_grad;
  const auto a = torch::randn({n, n});
  const auto b = torch::randn({n, n});
  auto c = torch::empty({n, n});
  torch::mm_out(c, a, b);  // warm-up
  double best = 0.0;
  const auto start = std::chrono::steady_clock::now();
  do {
    const auto t0 = std::chrono::steady_clock::now();
    torch::mm_out(c, a, b);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 2.0 * static_cast<double>(n) * n * n / s * 1e-9);
  } while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < min_seconds);
  return best;
}

EnvReport collect_env_report(bool measure_matmul) {
  EnvReport r;
  auto add = [&](const std::string& k, const std::string& v) { r.rows.emplace_back(k, v); };
  add("libtorch", std::string(TORCH_VERSION) + " (TORCH_VERSION_MAJOR " + std::to_string(TORCH_VERSION_MAJOR) + ")");
  const bool cuda = torch::cuda::is_available();
  add("CUDA", cuda ? "available, " + std::to_string(torch::cuda::device_count()) + " device(s)" : "not available");
  add("cuDNN", torch::cuda::cudnn_is_available() ? "available" : "not available");
  add("OpenCV", CV_VERSION);
  add("GEOS", GEOSversion());
  add("spdlog", std::to_string(SPDLOG_VER_MAJOR) + "." + std::to_string(SPDLOG_VER_MINOR) + "." +
                    std::to_string(SPDLOG_VER_PATCH));
  add("hardware threads", std::to_string(std::thread::hardware_concurrency()));
  add("intra-op threads", std::to_string(at::get_num_threads()) + " (flexmap sets run.num_threads, 0 = every core)");
  add("inter-op threads", std::to_string(at::get_num_interop_threads()));
  std::string devices = "cpu";
  for (int64_t i = 0; cuda && i < static_cast<int64_t>(torch::cuda::device_count()); ++i)
    devices += ", cuda:" + std::to_string(i);
  add("devices", devices);

  const threading::BlasInfo blas = threading::detect_blas();
  add("BLAS", (blas.is_openblas    ? "OpenBLAS"
               : blas.is_reference ? "reference BLAS"
                                   : "unknown") +
                  std::string(blas.library.empty() ? "" : " (" + blas.library + ")"));
  if (!blas.config.empty()) add("OpenBLAS config", blas.config);
  if (const char* core = std::getenv("OPENBLAS_CORETYPE")) add("OPENBLAS_CORETYPE", core);
  // The runtimes' start-up settings (threading/runtime_env.h) and who set them.
  const char* restarted = std::getenv("FLEXMAP_RUNTIME_ENV");
  for (const char* name : {"OMP_WAIT_POLICY", "OPENBLAS_NUM_THREADS", "OPENBLAS_THREAD_TIMEOUT"}) {
    const char* value = std::getenv(name);
    add(name, value ? value : "unset (runtime default)");
  }
  const std::string how = restarted ? restarted : "";
  add("runtime env", how == "1"                ? "set by flexmap at start-up (restarted once)"
                     : how == "restart failed" ? "restart failed: the runtimes kept their defaults"
                                               : "as inherited");
  if (blas.is_reference) {
    r.warnings.push_back(
        "libtorch runs its matrix products on the reference BLAS (about 30x slower): "
        "install libopenblas0-pthread (scripts/install_deps.sh)");
  } else if (!blas.is_openblas) {
    r.warnings.push_back("could not tell which BLAS provides sgemm_; matrix products may be slow");
  }
  const bool tc = tcmalloc_loaded();
  add("allocator", tc ? "tcmalloc" : "glibc malloc");
  if (!tc) r.warnings.push_back("tcmalloc is not loaded: large tensor allocations pay page faults (10x+ on attention)");
  if (measure_matmul) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f GFLOP/s (2048^3, %d threads)", measure_matmul_gflops(2048, 1.0),
                  at::get_num_threads());
    add("fp32 matmul", buf);
  }
  return r;
}

double measure_device_matmul_tflops(const std::string& device, bool bf16, int64_t n, double min_seconds) {
  torch::NoGradGuard no_grad;
  const torch::Device dev(device);
  const auto opts = torch::TensorOptions(bf16 ? torch::kBFloat16 : torch::kFloat32).device(dev);
  const auto a = torch::randn({n, n}, opts), b = torch::randn({n, n}, opts);
  auto c = torch::empty({n, n}, opts);
  auto sync = [&] {
    if (dev.is_cuda()) torch::cuda::synchronize(dev.has_index() ? dev.index() : -1);
  };
  torch::mm_out(c, a, b);  // warm-up
  sync();
  double best = 0.0, spent = 0.0;
  for (int i = 0; i < 3 || spent < min_seconds; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    torch::mm_out(c, a, b);
    sync();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spent += dt;
    best = std::max(best, 2.0 * static_cast<double>(n) * static_cast<double>(n) * static_cast<double>(n) / dt * 1e-12);
  }
  return best;
}

#if defined(FLEXMAP_WITH_CUDA)
namespace {
int cuda_index(const torch::Device& d) { return d.has_index() ? d.index() : c10::cuda::current_device(); }
}  // namespace
#endif

double cuda_peak_mib(const std::string& device) {
  const torch::Device d(device);
  if (!d.is_cuda()) return -1;
#if defined(FLEXMAP_WITH_CUDA)
  const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(cuda_index(d));
  return static_cast<double>(stats.allocated_bytes[0].peak) / (1024.0 * 1024.0);  // [0]: all pools
#else
  return -1;
#endif
}

void reset_cuda_peak(const std::string& device) {
  const torch::Device d(device);
  if (!d.is_cuda()) return;
#if defined(FLEXMAP_WITH_CUDA)
  c10::cuda::CUDACachingAllocator::resetPeakStats(cuda_index(d));
#endif
}

}  // namespace flexmap::experiment
