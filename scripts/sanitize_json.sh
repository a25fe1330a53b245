#!/usr/bin/env bash
# Builds the JSON / result-file reader tests (tests/io/test_json.cpp,
# tests/evaluation/test_result_file_mutation.cpp) alone with AddressSanitizer and UndefinedBehaviorSanitizer
# and runs them: the readers of outside data under the sanitizers in a few minutes, without a
# sanitized build of the whole tree (FLEXMAP_SANITIZE=address takes about an hour here).
# --thread: the streamed evaluation (tests/evaluation/test_streamed_evaluation.cpp: parsing threads that
# match frames and accumulate mIoU concurrently) under ThreadSanitizer instead.
#   scripts/sanitize_json.sh [--thread] [Catch2 test filters...]
#   FLEXMAP_SANITIZE_DIR  build folder (default: build-sanitize-json, build-sanitize-threads)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=address
if [ "${1:-}" = "--thread" ]; then
  mode=thread
  shift
fi
sources=(
  flexmap/core/error.cpp flexmap/core/atomic_file.cpp
  flexmap/io/json/json_number.cpp flexmap/io/json/json_cursor.cpp flexmap/io/json/json_stream.cpp
  flexmap/geometry/camera.cpp flexmap/geometry/transform.cpp flexmap/geometry/polyline.cpp
  flexmap/evaluation/result_file_parse.cpp flexmap/evaluation/result_file_read.cpp flexmap/evaluation/result_file_write.cpp
)
if [ "$mode" = address ]; then
  out=${FLEXMAP_SANITIZE_DIR:-build-sanitize-json}
  flags=(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  sources+=(tests/io/test_json.cpp tests/evaluation/test_result_file_mutation.cpp)
  libs=()
else
  out=${FLEXMAP_SANITIZE_DIR:-build-sanitize-threads}
  flags=(-fsanitize=thread)
  sources+=(flexmap/core/progress.cpp flexmap/geometry/view_frame.cpp flexmap/evaluation/evaluator.cpp
            flexmap/evaluation/evaluate.cpp flexmap/evaluation/chamfer.cpp flexmap/evaluation/average_precision.cpp
            flexmap/evaluation/miou.cpp flexmap/evaluation/scene_map.cpp tests/evaluation/test_streamed_evaluation.cpp
            tests/evaluation/test_scene_map.cpp)
  libs=(-lopencv_core -lopencv_imgproc -lspdlog -lfmt)
fi
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(ccache); fi
mkdir -p "$out"
main="$out/main.cpp"
printf '#define CATCH_CONFIG_MAIN\n#include <catch2/catch.hpp>\n' > "$main"
objects=()
for src in "${sources[@]}" "$main"; do
  obj="$out/$(echo "$src" | tr '/' '_').o"
  echo "compiling $src"
  "${launcher[@]}" ${CXX:-g++} -std=c++17 -O1 -g "${flags[@]}" -DSPDLOG_FMT_EXTERNAL -DFLEXMAP_SOURCE_DIR="\"$PWD\"" \
    -I. -Itests -I/usr/include/eigen3 -I/usr/include/opencv4 -I/usr/include/torch/csrc/api/include \
    -c "$src" -o "$obj" &
  while [ "$(jobs -r | wc -l)" -ge "${FLEXMAP_JOBS:-2}" ]; do sleep 0.2; done
  objects+=("$obj")
done
wait
${CXX:-g++} "${flags[@]}" "${objects[@]}" -o "$out/test_sanitized" "${libs[@]}" -lpthread
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 TSAN_OPTIONS=halt_on_error=1 \
  "$out/test_sanitized" "$@"
