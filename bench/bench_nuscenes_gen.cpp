// Writes a nuScenes-shaped table set (v1.0-trainval counts at scale 1) for the table reader benchmarks:
//   bench_nuscenes_gen --dir D [--scale 1.0] [--seed 1] [--version v1.0-trainval]
// Prints the row counts, the bytes written and the time taken.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "bench/bench_args.h"
#include "bench/nuscenes_table_gen.h"

int main(int argc, char** argv) {
  using namespace flexmap::bench;
  TableGenOptions o;
  o.dir = arg(argc, argv, "dir", "");
  o.version = arg(argc, argv, "version", o.version);
  if (o.dir.empty() || has_flag(argc, argv, "help")) {
    std::fprintf(stderr, "usage: bench_nuscenes_gen --dir D [--scale X] [--seed N] [--version V]\n");
    return 2;
  }
  try {
    o.scale = std::stod(arg(argc, argv, "scale", "1.0"));
    o.seed = std::stoull(arg(argc, argv, "seed", "1"));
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_nuscenes_gen: %s\n", e.what());
    return 1;
  }
  return 0;
}
