// The Catch2 main shared by every test binary. Like the apps, a test binary restarts itself once
// with the OpenMP / OpenBLAS start-up settings when they are missing (core/threading/runtime_env.h),
// with one BLAS thread: ctest runs two tests at a time on two cores.
#if FLEXMAP_CATCH2_MAJOR == 2
#define CATCH_CONFIG_RUNNER  // Catch2 2 compiles its runner into the file that defines this
#endif

#include "flexmap/core/threading/runtime_env.h"
#include "support/catch.h"

int main(int argc, char** argv) {
  flexmap::threading::apply_runtime_env(argc, argv, /*blas_threads=*/1);
  return Catch::Session().run(argc, argv);
}
