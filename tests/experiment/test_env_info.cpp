#include "flexmap/core/threading/blas.h"
#include "flexmap/experiment/env_info.h"
#include "support/catch.h"

TEST_CASE("the BLAS behind libtorch is found and is not the reference one", "[core][env]") {
  const auto blas = flexmap::threading::detect_blas();
  INFO("sgemm_ from " << blas.library);
  CHECK_FALSE(blas.library.empty());
  CHECK(blas.is_openblas);  // scripts/install_deps.sh installs libopenblas0-pthread
  CHECK_FALSE(blas.is_reference);
}

TEST_CASE("test binaries run on tcmalloc", "[core][env]") {
#if defined(FLEXMAP_WITH_TCMALLOC)
  CHECK(flexmap::experiment::tcmalloc_loaded());
#else
  CHECK_FALSE(flexmap::experiment::tcmalloc_loaded());  // sanitizer builds or -DFLEXMAP_USE_TCMALLOC=OFF
#endif
}

TEST_CASE("the environment report lists versions and measures the matmul roof", "[core][env]") {
  const auto report = flexmap::experiment::collect_env_report(false);
  std::vector<std::string> labels;
  for (const auto& row : report.rows) labels.push_back(row.first);
  for (const char* label : {"libtorch", "CUDA", "OpenCV", "GEOS", "intra-op threads", "devices", "BLAS", "allocator"}) {
    CHECK(std::find(labels.begin(), labels.end(), label) != labels.end());
  }
#if defined(FLEXMAP_WITH_TCMALLOC)
  CHECK(report.warnings.empty());
#endif
  // A tiny product: any working BLAS does well over 0.5 GFLOP/s (the reference one ~5).
  CHECK(flexmap::experiment::measure_matmul_gflops(128, 0.02) > 0.5);
}
