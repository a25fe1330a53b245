// flexmap_env: prints the libraries, threads, devices, BLAS and allocator this build runs with.
#include <cstdio>

#include "flexmap/experiment/app.h"
#include "flexmap/experiment/env_info.h"

int main(int argc, char** argv) {
  const flexmap::AppSpec spec{
      "flexmap_env",
      "Print libtorch / CUDA / OpenCV / GEOS versions, threads, devices, the BLAS and the allocator.",
      /*uses_config=*/false,
      {{"bench", "", "also measure the fp32 matrix-product rate (about 2 s)", false}}};
  return flexmap::experiment::run_app(spec, argc, argv, [](flexmap::experiment::AppContext& ctx) {
    const auto report = flexmap::experiment::collect_env_report(ctx.cli.flag("bench"));
    for (const auto& [label, value] : report.rows) std::printf("%-18s %s\n", (label + ":").c_str(), value.c_str());
    for (const auto& w : report.warnings) std::printf("WARNING: %s\n", w.c_str());
    return 0;
  });
}
