#!/usr/bin/env bash
# The NCCL build of the GPU check (scripts/gpu_check/benchmarks.tsv, docs/gpu_check.md): compiles the
# distributed library with -DFLEXMAP_WITH_NCCL=ON against the wheel's c10d headers and NCCL's nccl.h,
# and links bench_dist with it, in the check's build folder. The folder is configured back to
# FLEXMAP_WITH_NCCL=OFF afterwards, whatever happened, so that a later build of the check's targets
# is the usual one (it recompiles the distributed library).
#   scripts/gpu_check/nccl_build.sh BUILD_DIR NCCL_HOME JOBS
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: scripts/gpu_check/nccl_build.sh BUILD_DIR NCCL_HOME JOBS" >&2
  exit 2
fi
build_dir=$1 nccl=$2 jobs=$3
root=$(cd "$(dirname "$0")/../.." && pwd)
if [ ! -f "$nccl/include/nccl.h" ]; then
  echo "nccl_build: $nccl/include/nccl.h not found" >&2
  exit 1
fi
restore() {
  if ! cmake -S "$root" -B "$build_dir" -DFLEXMAP_WITH_NCCL=OFF >/dev/null; then
    echo "nccl_build: could not configure $build_dir back to FLEXMAP_WITH_NCCL=OFF" >&2
  fi
}
trap restore EXIT
# find_path(nccl.h) in flexmap/distributed/CMakeLists.txt looks in $NCCL_HOME/include.
NCCL_HOME=$nccl cmake -S "$root" -B "$build_dir" -DFLEXMAP_WITH_NCCL=ON -UFLEXMAP_NCCL_INCLUDE -UFLEXMAP_NCCL_LIBRARY
grep -E '^FLEXMAP_NCCL_(INCLUDE|LIBRARY)' "$build_dir/CMakeCache.txt" || true
cmake --build "$build_dir" --parallel "$jobs" --target flexmap_distributed bench_dist
echo "nccl_build: flexmap_distributed and bench_dist built with FLEXMAP_WITH_NCCL=ON"
