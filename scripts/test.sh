#!/usr/bin/env bash
# The test command (README): installs dependencies, builds, runs the test suite.
#   scripts/test.sh           every test except those tagged [slow]
#   scripts/test.sh --slow    only the [slow] ones
#   scripts/test.sh --all     both
#   scripts/test.sh --sanitize   the default suite built with AddressSanitizer + UndefinedBehavior-
#                                Sanitizer (project code at -O1, tcmalloc off) into build-sanitize/
#                                (FLEXMAP_BUILD_DIR to change): any report fails its test
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-default}
bash scripts/install_deps.sh
if [ "$mode" = --sanitize ]; then
  export FLEXMAP_BUILD_DIR=${FLEXMAP_BUILD_DIR:-build-sanitize}
  export FLEXMAP_CMAKE_ARGS="${FLEXMAP_CMAKE_ARGS:-} -DFLEXMAP_SANITIZE=address,undefined"
  # The apps the tests start inherit these. libtorch is not instrumented, so the ODR check across
  # its boundary is off; its one known leak is suppressed (tests/sanitizers/lsan.supp).
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:exitcode=86:detect_odr_violation=0:halt_on_error=1
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:exitcode=86
fi
bash scripts/build.sh
build_dir=${FLEXMAP_BUILD_DIR:-build}
# Passive OpenMP waiting and one OpenBLAS thread per test are test properties (tests/CMakeLists.txt).
cd "$build_dir"
case "$mode" in
  # "device" entries repeat the [device] cases as one run per binary, for scripts/gpu_check.sh.
  default|--sanitize) ctest --output-on-failure --parallel "${FLEXMAP_JOBS:-2}" -LE 'slow|device' ;;
  --slow)  ctest --output-on-failure -L slow ;;
  --all)   ctest --output-on-failure --parallel "${FLEXMAP_JOBS:-2}" -LE device ;;
  *) echo "usage: scripts/test.sh [--slow|--all|--sanitize]" >&2; exit 2 ;;
esac
