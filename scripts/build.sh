#!/usr/bin/env bash
# Configures (once) and builds FlexMap C++ into build/ (incremental when already built).
#   FLEXMAP_BUILD_DIR   build folder (default: build)
#   FLEXMAP_JOBS        parallel jobs (default: 2)
#   FLEXMAP_CMAKE_ARGS  extra configure arguments, e.g. "-DCMAKE_PREFIX_PATH=/opt/libtorch"
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${FLEXMAP_BUILD_DIR:-build}
jobs=${FLEXMAP_JOBS:-2}
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  # shellcheck disable=SC2086
  cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release ${FLEXMAP_CMAKE_ARGS:-}
fi
cmake --build "$build_dir" --parallel "$jobs" "$@"
