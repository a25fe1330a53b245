// Writes a nuScenes-shaped table set (v1.0-trainval counts at scale 1) for the table reader benchmarks:
//   bench_nuscenes_gen --dir D [--scale 1.0] [--seed 1] [--version v1.0-trainval]
// Prints the row counts, the bytes written and the time taken.
#include <chrono>
#include <cstdio>
#include <string>

#include "bench/nuscenes_table_gen.h"
#include "flexmap/core/error.h"
#include "flexmap/experiment/app.h"

namespace {

int run(flexmap::experiment::AppContext& ctx) {
  using namespace flexmap::bench;
  const auto& cli = ctx.cli;
  TableGenSettings o;
  const auto dir = cli.value("dir");
  if (!dir) throw flexmap::usage_error("missing --dir D (see bench_nuscenes_gen --help)");
  o.dir = *dir;
  o.version = cli.value("version").value_or(o.version);
  o.scale = cli.number("scale").value_or(1.0);
  if (!(o.scale > 0)) throw flexmap::usage_error("--scale: expected a number > 0, got '" + *cli.value("scale") + "'");
  o.seed = static_cast<uint64_t>(cli.non_negative("seed").value_or(1));
  const auto t0 = std::chrono::steady_clock::now();
  const TableGenSummary s = generate_nuscenes_tables(o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("dir %s/%s scale %g seed %llu\n", o.dir.c_str(), o.version.c_str(), o.scale,
              static_cast<unsigned long long>(o.seed));
  std::printf("scenes %lld samples %lld sample_data %lld ego_poses %lld calibrated_sensors %lld\n",
              static_cast<long long>(s.scenes), static_cast<long long>(s.samples),
              static_cast<long long>(s.sample_data), static_cast<long long>(s.ego_poses),
              static_cast<long long>(s.calibrated_sensors));
  std::printf("bytes %lld (%.1f MB) in %.2f s (%.1f MB/s)\n", static_cast<long long>(s.bytes), s.bytes / 1e6, secs,
              s.bytes / 1e6 / secs);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{
      "bench_nuscenes_gen", "Write a nuScenes-shaped table set for the table reader benchmarks.", false, {}};
  spec.options = {{"dir", "D", "the output folder (the tables go to D/<version>)", false},
                  {"scale", "X", "row counts relative to v1.0-trainval (default 1.0)", false},
                  {"seed", "N", "random seed (default 1)", false},
                  {"version", "V", "the table folder's name (default v1.0-trainval)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run);
}
