#!/usr/bin/env bash
# The GPU check (docs/gpu_check.md). On a GPU host that has only PyTorch's Python wheel (libtorch 2.x
# with CUDA), the CUDA toolkit, CMake, ninja and a C++ compiler, and no internet: unpacks the Debian
# packages that scripts/fetch_gpu_debs.sh downloaded (third_party/gpu_debs) into a prefix, builds
# FlexMap C++ against the wheel's libtorch and that prefix, runs the [device] tests on CUDA
# (ctest -L device) and the GPU benchmarks (the table scripts/gpu_check/benchmarks.tsv), and prints
# one JSON object on stdout (progress goes to stderr), also written to --out, or to
# $OUT/gpu_check.json when $OUT is set. Its helpers and data files are in scripts/gpu_check/.
#
# Phases (--phase, comma-separated, always run in this order; default all = build,device,bench):
#   build   unpack and check the prefix, configure (fresh), build the test binaries that have
#           [device] cases (not the whole project)
#   device  ctest -L device for those binaries, with FLEXMAP_TEST_DEVICE=cuda
#   bench   build the benchmarks' targets (ninja: nothing when they are built) and run the table
# On one warm machine in two calls: --phase build,device --budget 420, then --phase bench.
# Every step has a time limit inside a total budget (--budget); a failed step is recorded (status,
# exit code, the end of its log) and the later steps still run where they can. The exit status is 1
# when any step failed or was incomplete, 2 for a usage error.
#
#   scripts/gpu_check.sh [options]
#     --phase LIST        build, device, bench or all, comma-separated (default all)
#     --debs DIR          the .deb folder (default third_party/gpu_debs)
#     --prefix DIR        where the .debs are unpacked (default build-gpu/prefix; emptied first)
#     --build-dir DIR     the build folder (default build-gpu)
#     --out FILE          the JSON result (default $OUT/gpu_check.json when $OUT is set,
#                         else <build-dir>/gpu_check.json); the logs go next to it (gpu_check_logs/)
#     --jobs N            parallel compile jobs (default 16)
#     --budget S          seconds for this call (default 540: the device allows 600 per command)
#     --torch-prefix DIR  libtorch's CMake prefix instead of the wheel's torch.utils.cmake_prefix_path
#     --cmake-arg ARG     one more configure argument (repeatable)
#     --no-build          build nothing: no build phase, and the bench phase does not build its
#                         targets; the prefix and build folder are used as they are
#     --unpack-only       unpack and check the prefix, print the environment for it, stop
#     --configure-only    stop after the configure step (needs no GPU: checks the prefix anywhere)
#     --dry-run           print the commands of the selected phases, run none
#     -h, --help          this text
set -euo pipefail
# Empty arrays under set -u ("${a[@]}") need bash >= 4.4.
if ((BASH_VERSINFO[0] < 4 || (BASH_VERSINFO[0] == 4 && BASH_VERSINFO[1] < 4))); then
  echo "gpu_check: bash >= 4.4 needed, this is $BASH_VERSION" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
root=$PWD
G=scripts/gpu_check
# shellcheck source=scripts/gpu_check/prefix.sh
source "$G/prefix.sh"  # lib_dirs, ARCH_LIB

usage() { awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"; }  # the header
usage_error() {
  echo "gpu_check: $* (scripts/gpu_check.sh --help)" >&2
  exit 2
}

phase_arg=all
debs=third_party/gpu_debs
prefix=build-gpu/prefix
build_dir=build-gpu
out=""
jobs=16
budget=540
torch_prefix=""
extra_cmake=()
stop_after=""  # prefix | configure
dry_run=0
no_build=0
while [ $# -gt 0 ]; do
  case "$1" in
    --phase) phase_arg=$2; shift 2 ;;
    --debs) debs=$2; shift 2 ;;
    --prefix) prefix=$2; shift 2 ;;
    --build-dir) build_dir=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --budget) budget=$2; shift 2 ;;
    --torch-prefix) torch_prefix=$2; shift 2 ;;
    --cmake-arg) extra_cmake+=("$2"); shift 2 ;;
    --unpack-only) stop_after=prefix; shift ;;
    --configure-only) stop_after=configure; shift ;;
    --dry-run) dry_run=1; shift ;;
    --no-build) no_build=1; shift ;;
    -h | --help) usage; exit 0 ;;
    *) usage_error "unknown argument '$1'" ;;
  esac
done
want_build=0 want_device=0 want_bench=0
IFS=, read -ra phase_words <<<"$phase_arg"
for p in "${phase_words[@]}"; do
  case "$p" in
    all) want_build=1 want_device=1 want_bench=1 ;;
    build) want_build=1 ;;
    device) want_device=1 ;;
    bench) want_bench=1 ;;
    *) usage_error "unknown phase '$p' (build, device, bench, all)" ;;
  esac
done
if [ -n "$stop_after" ]; then want_build=1 want_device=0 want_bench=0; fi
if [ "$no_build" -eq 1 ]; then
  if [ -n "$stop_after" ] || { [ "$want_build" -eq 1 ] && [ "$want_device$want_bench" = 00 ]; }; then
    usage_error "--no-build leaves nothing of the build phase to do"
  fi
  want_build=0
fi
phases=()
if [ "$want_build" -eq 1 ]; then phases+=(build); fi
if [ "$want_device" -eq 1 ]; then phases+=(device); fi
if [ "$want_bench" -eq 1 ]; then phases+=(bench); fi
case "$jobs$budget" in *[!0-9]*) usage_error "--jobs and --budget take whole numbers" ;; esac

mkdir -p "$build_dir"
prefix=$(realpath -m "$prefix")
build_dir=$(realpath "$build_dir")
if [ -z "$out" ]; then
  if [ -n "${OUT:-}" ]; then out=$OUT/gpu_check.json; else out=$build_dir/gpu_check.json; fi
fi
mkdir -p "$(dirname "$out")"
out=$(realpath -m "$out")
logs=$(dirname "$out")/gpu_check_logs
records=$logs/records  # one file per step, read by write_result.py
rm -rf "$records"
mkdir -p "$records" "$logs/cases"
deadline=$((SECONDS + budget))

say() { echo "gpu_check: $*" >&2; }

# ---- step records (write_result.py reads them; its header describes the format) ----------------
rec_n=0 rec_file=""
esc() {
  local s=$1
  s=${s//\\/\\\\}
  s=${s//$'\t'/\\t}
  s=${s//$'\n'/\\n}
  printf '%s' "$s"
}
rec() { printf '%s\t%s\n' "$1" "$(esc "$2")" >>"$rec_file"; }  # rec KEY VALUE
rec_list() {                                                   # rec_list KEY VALUES...
  local key=$1 v
  shift
  printf '%s[]\n' "$key" >>"$rec_file"
  for v in "$@"; do printf '%s[]\t%s\n' "$key" "$(esc "$v")" >>"$rec_file"; done
}
rec_begin() {  # rec_begin NAME GROUP [KIND]: starts the next record
  rec_n=$((rec_n + 1))
  rec_file=$records/$(printf '%02d' "$rec_n")-$1.tsv
  : >"$rec_file"
  rec name "$1"
  rec group "$2"
  if [ -n "${3:-}" ]; then rec kind "$3"; fi
}
rec_step() {  # rec_step NAME GROUP KIND [STATUS]: the step that run_step ran (STATUS overrides its status)
  rec_begin "$1" "$2" "$3"
  rec status "${4:-$step_status}"
  rec exit_code "$step_rc"
  rec seconds "$step_seconds"
  rec limit_s "$step_limit"
  rec log "$step_log"
}

# ---- steps ----------------------------------------------------------------------------------------
cut_limit() {  # cut_limit LIMIT_S: the limit cut to what is left of the budget (10 s kept for the result)
  local left=$((deadline - SECONDS - 10))
  if [ "$1" -gt "$left" ]; then echo "$left"; else echo "$1"; fi
}
# run_step NAME LIMIT_S CMD...: runs CMD from the repository root with its output in $logs/NAME.log,
# under `timeout` (LIMIT_S, cut to what is left of the budget); in a dry run only prints it. Sets
# step_status (ok | failed | timeout | skipped | dry-run), step_rc, step_seconds, step_limit,
# step_log. Never fails the script.
run_step() {
  local name=$1
  step_limit=$(cut_limit "$2")
  shift 2
  step_log=$logs/$name.log step_rc=0 step_seconds=0
  say "$name: $(printf '%q ' "$@")"
  if [ "$dry_run" -eq 1 ]; then
    step_status=dry-run
    return
  fi
  if [ "$step_limit" -lt 5 ]; then
    step_status=skipped step_rc=125
    echo "out of time: the budget of $budget s is spent" >"$step_log"
    say "$name: skipped (the budget of $budget s is spent)"
    return
  fi
  local t0=$SECONDS
  timeout --kill-after=10 "$step_limit" "$@" >"$step_log" 2>&1 </dev/null || step_rc=$?
  step_seconds=$((SECONDS - t0))
  if [ "$step_rc" -eq 0 ]; then
    step_status=ok
  elif [ "$step_rc" -eq 124 ] || [ "$step_rc" -eq 137 ]; then
    step_status=timeout
  else
    step_status=failed
  fi
  say "$name: $step_status (exit $step_rc, $step_seconds s)"
}
one_line() { printf '%s' "$1" | tr '\n' ' ' | tr -s ' '; }  # a message written over several lines
# fail_step NAME MESSAGE: records a step that could not run at all.
fail_step() {
  local message
  message=$(one_line "$2")
  step_rc=-1 step_seconds=0 step_limit=0 step_log=""
  say "$1: $message"
  rec_step "$1" step plain failed
  rec error "$message"
}
# finish: the result (write_result.py prints it and sets the exit status), then exit.
finish() {
  local rc=0
  python3 "$G/write_result.py" --records "$records" --out "$out" --seconds "$SECONDS" || rc=$?
  say "result: $out, logs: $logs"
  exit "$rc"
}

# ---- the host ---------------------------------------------------------------------------------------
if ! command -v python3 >/dev/null 2>&1; then
  say "python3 not found: the wheel's facts and the JSON result need it"
  exit 1
fi
torch_version="" torch_cuda="" torch_abi="" torch_cmake="" gpu_name="" gpu_arch=""
cudnn_include="" cudnn_library="" nccl_dir=""
if [ -z "$torch_prefix" ]; then
  # The wheel's facts (torch_query.py); its JSON copy goes to the records.
  while IFS= read -r line; do
    case "$line" in
      version=*) torch_version=${line#*=} ;;
      cuda=*) torch_cuda=${line#*=} ;;
      abi=*) torch_abi=${line#*=} ;;
      cmake=*) torch_cmake=${line#*=} ;;
      gpu=*) gpu_name=${line#*=} ;;
      arch=*) gpu_arch=${line#*=} ;;
      cudnn_include=*) cudnn_include=${line#*=} ;;
      cudnn_library=*) cudnn_library=${line#*=} ;;
      nccl=*) nccl_dir=${line#*=} ;;
    esac
  done < <(timeout 120 python3 "$G/torch_query.py" --json "$records/torch.json" 2>"$logs/torch_query.log" || true)
  torch_prefix=$torch_cmake
fi
# Without Python's torch (--torch-prefix), the ABI comes from libtorch's CMake config, which sets the flag.
if [ -z "$torch_abi" ] && [ -n "$torch_prefix" ]; then
  torch_abi=$(grep -rhoE '_GLIBCXX_USE_CXX11_ABI=[01]' "$torch_prefix" --include=TorchConfig.cmake 2>/dev/null |
    head -n 1 | cut -d= -f2) || true
fi
driver=""
if command -v nvidia-smi >/dev/null 2>&1; then
  driver=$(nvidia-smi --query-gpu=driver_version --format=csv,noheader 2>/dev/null | sed -n 1p) || true
  if [ -z "$gpu_name" ]; then gpu_name=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | sed -n 1p) || true; fi
fi
nvcc=$(command -v nvcc || true)
if [ -z "$nvcc" ] && [ -x "${CUDA_HOME:-/usr/local/cuda}/bin/nvcc" ]; then nvcc=${CUDA_HOME:-/usr/local/cuda}/bin/nvcc; fi
cuda_toolkit=""
if [ -n "$nvcc" ]; then cuda_toolkit=$("$nvcc" --version 2>/dev/null | sed -n 's/.*release \([0-9.]*\),.*/\1/p'); fi
version_of() { "$@" 2>/dev/null | sed -n 1p || true; }  # the first line of a --version

rec_begin run run
rec_list phases "${phases[@]}"
rec dry_run "$([ "$dry_run" -eq 1 ] && echo true || echo false)"
rec jobs "$jobs"
rec budget "$budget"
rec build_dir "$build_dir"
rec prefix "$prefix"
rec torch_prefix "$torch_prefix"
rec torch_abi "$torch_abi"
rec nvcc "$nvcc"
rec cuda_toolkit "$cuda_toolkit"
rec driver "$driver"
rec gpu "$gpu_name"
rec glibc "$(getconf GNU_LIBC_VERSION 2>/dev/null | awk '{print $2}' || true)"
rec cxx "$(version_of "${CXX:-c++}" --version)"
rec cmake "$(version_of cmake --version)"
rec ninja "$(version_of ninja --version)"
rec ccache "$(command -v ccache >/dev/null && echo true || echo false)"

# The test binaries that have [device] cases: test_<area> for each area of tests/CMakeLists.txt's
# foreach list whose sources name the tag in a string.
device_targets=() device_bins=()
read -ra test_areas <<<"$(sed -n 's/^foreach(area \(.*\))$/\1/p' tests/CMakeLists.txt)"
for area in "${test_areas[@]}"; do
  if [ -f "tests/$area/CMakeLists.txt" ] && grep -rqE '"[^"]*\[device\][^"]*"' "tests/$area" --include='*.cpp'; then
    device_targets+=("test_$area")
    device_bins+=("$build_dir/tests/$area/test_$area")
  fi
done
# The benchmarks' table (benchmarks.tsv) and the targets its commands name ({build}/<dir>/<target>).
trim() {
  local s=$1
  s=${s#"${s%%[![:space:]]*}"}
  s=${s%"${s##*[![:space:]]}"}
  printf '%s' "$s"
}
bench_rows=() bench_targets=() bench_bins=()
while IFS= read -r line || [ -n "$line" ]; do
  case "$(trim "$line")" in '' | '#'*) continue ;; esac
  bench_rows+=("$line")
  first=$(trim "${line##*|}")
  first=${first%% *}
  if [[ "$first" == '{build}/'* ]]; then
    t=${first##*/}
    if [[ " ${bench_targets[*]} " != *" $t "* ]]; then
      bench_targets+=("$t")
      bench_bins+=("$build_dir/${first#\{build\}/}")
    fi
  fi
done <"$G/benchmarks.tsv"

# The host check: libtorch's ABI must be the cxx11 one of Debian's C++ libraries (yaml-cpp, spdlog,
# OpenCV, GEOS's C++ core; GEOS is used through its C API, but the others are C++).
host_error=""
add_error() { host_error+="${host_error:+; }$(one_line "$1")"; }
if [ "$want_build" -eq 1 ] && [ "$stop_after" != prefix ]; then  # the configure needs libtorch
  if [ -z "$torch_prefix" ]; then
    add_error "no libtorch: python3 $G/torch_query.py failed
      ($(tail -n 3 "$logs/torch_query.log" 2>/dev/null | tr '\n' ' ' | sed 's/ *$//')) and no --torch-prefix"
  elif [ "$torch_abi" != 1 ]; then
    add_error "libtorch ${torch_version:-at $torch_prefix} was built with _GLIBCXX_USE_CXX11_ABI=${torch_abi:-?}
      (torch._C._GLIBCXX_USE_CXX11_ABI); Debian's C++ libraries (yaml-cpp, spdlog, OpenCV) use the cxx11
      ABI (=1), and the two cannot be linked together: use a wheel built with the cxx11 ABI (PyTorch's pip
      wheels from 2.7 on, and 2.6's cu126 ones; earlier wheels are pre-cxx11) or a cxx11-ABI libtorch zip
      (--torch-prefix)"
  elif [ -z "$nvcc" ] && [ -n "$torch_cuda" ] && [ "$torch_cuda" != None ]; then
    add_error "no nvcc (PATH, \$CUDA_HOME/bin, /usr/local/cuda/bin): the CMake config of libtorch $torch_version
      (CUDA $torch_cuda) needs the CUDA toolkit"
  fi
fi
if [ "$want_build" -eq 1 ] && { [ ! -f "$debs/stubs.txt" ] || ! compgen -G "$debs/*.deb" >/dev/null; }; then
  add_error "no .deb files in $debs (run scripts/fetch_gpu_debs.sh on a Debian 12 machine and copy $debs here)"
fi
tools=(timeout env)
if [ "$want_build" -eq 1 ]; then tools+=(dpkg-deb readelf ldd "${CC:-cc}" "${CXX:-c++}" cmake ninja); fi
if [ "$want_device" -eq 1 ]; then tools+=(ctest ldd); fi
if [ "$want_bench" -eq 1 ]; then tools+=(cmake ninja ldd); fi
for tool in "${tools[@]}"; do
  if ! command -v "$tool" >/dev/null 2>&1; then add_error "$tool not found"; fi
done
step_rc=0 step_seconds=0 step_limit=0 step_log="" step_status=ok
if [ -n "$host_error" ]; then
  fail_step host "$host_error"
  if [ "$dry_run" -eq 0 ]; then finish; fi  # a dry run goes on to print the commands
else
  rec_step host step plain ok
  rec torch_version "$torch_version"
fi
say "phases: ${phases[*]}; budget $budget s; build folder $build_dir"

# The environment of the tests and benchmarks (set_run_env once the prefix exists: lib_dirs looks).
RUN_ENV=()
set_run_env() {
  RUN_ENV=(env "LD_LIBRARY_PATH=$(lib_dirs "$prefix")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" FLEXMAP_TEST_DEVICE=cuda)
}
stop_if_failed() {  # stop_if_failed NAME: writes the result and exits when the step just run failed
  if [ "$step_status" != ok ] && [ "$step_status" != dry-run ]; then
    say "$1: $step_status, see $step_log"
    if [ -f "$step_log" ]; then tail -n 20 "$step_log" >&2; fi
    finish
  fi
}

# ---- the build phase ------------------------------------------------------------------------------
configure_args() {  # the configure command line, NUL-separated
  local libs tp=$torch_prefix
  libs=$(lib_dirs "$prefix")
  if [ -z "$tp" ]; then tp="<torch.utils.cmake_prefix_path>"; fi  # a dry run without torch
  local c=(cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
    "-DCMAKE_PREFIX_PATH=$tp;$prefix/usr"
    -DFLEXMAP_USE_TCMALLOC=OFF  # not in the prefix; the wheel's libtorch allocates CUDA memory itself
    # The prefix's CMake packages, named one by one (CMake searches lib/x86_64-linux-gnu only when
    # it detects a Debian-style multiarch compiler).
    "-DOpenCV_DIR=$prefix/$ARCH_LIB/cmake/opencv4"
    "-Dyaml-cpp_DIR=$prefix/$ARCH_LIB/cmake/yaml-cpp"
    "-Dspdlog_DIR=$prefix/$ARCH_LIB/cmake/spdlog"
    "-Dfmt_DIR=$prefix/$ARCH_LIB/cmake/fmt"
    "-DGEOS_DIR=$prefix/$ARCH_LIB/cmake/GEOS"
    "-DEigen3_DIR=$prefix/usr/share/eigen3/cmake"
    "-Dnlohmann_json_DIR=$prefix/usr/share/cmake/nlohmann_json"
    "-DCatch2_DIR=$prefix/usr/lib/cmake/Catch2"
    "-DPKG_CONFIG_EXECUTABLE=$prefix/flexmap_bin/pkg-config"
    # The linker must find the NEEDED libraries of the prefix's libraries (libtiff, the stubs, ...).
    "-DCMAKE_EXE_LINKER_FLAGS=-Wl,-rpath-link,$libs"
    "-DCMAKE_SHARED_LINKER_FLAGS=-Wl,-rpath-link,$libs")
  if [ -n "$nvcc" ]; then
    local cuda_home
    cuda_home=$(dirname "$(dirname "$(realpath "$nvcc")")")
    # libtorch's CMake config enables CUDA and looks for the toolkit (old and new CMake variables).
    c+=("-DCMAKE_CUDA_COMPILER=$nvcc" "-DCUDAToolkit_ROOT=$cuda_home" "-DCUDA_TOOLKIT_ROOT_DIR=$cuda_home")
  fi
  if [ -n "$gpu_arch" ]; then
    # The GPU's architecture, so that neither CMake nor libtorch's config probes for one (the
    # project has no CUDA sources: this only settles the CUDA language's checks).
    c+=("-DTORCH_CUDA_ARCH_LIST=$gpu_arch" "-DCMAKE_CUDA_ARCHITECTURES=${gpu_arch/./}")
  fi
  if [ -n "$cudnn_include" ] && [ -n "$cudnn_library" ]; then  # the wheel's nvidia-cudnn package
    c+=("-DCUDNN_INCLUDE_PATH=$cudnn_include" "-DCUDNN_LIBRARY_PATH=$cudnn_library")
  fi
  printf '%s\0' "${c[@]}" "${extra_cmake[@]}"
}

if [ "$want_build" -eq 1 ]; then
  run_step prefix 120 bash "$G/prefix.sh" "$debs" "$prefix"
  rec_step prefix step plain
  rec debs "$(find "$debs" -maxdepth 1 -name '*.deb' 2>/dev/null | wc -l)"
  stop_if_failed prefix
  set_run_env
  if [ "$stop_after" = prefix ]; then
    say "prefix ready; to use it by hand:"
    echo "export LD_LIBRARY_PATH=$(lib_dirs "$prefix")\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}" >&2
    echo "export PKG_CONFIG=$prefix/flexmap_bin/pkg-config" >&2
    finish
  fi
  # A fresh configure: a build folder configured against another libtorch or prefix would mislead.
  # The C++ standard and the CUDA::nvToolsExt guard are the project's (cmake/FlexmapTorchCompat.cmake).
  mapfile -d '' cfg < <(configure_args)
  if [ "$dry_run" -eq 0 ]; then rm -f "$build_dir/CMakeCache.txt"; fi
  run_step configure 180 "${cfg[@]}"
  rec_step configure step configure
  rec_list command "${cfg[@]}"
  stop_if_failed configure
  if [ "$stop_after" = configure ]; then finish; fi
  # Only what the device phase runs; -k 0 keeps going past a failing target.
  run_step build 420 cmake --build "$build_dir" --parallel "$jobs" --target "${device_targets[@]}" -- -k 0
  rec_step build step build
  rec_list targets "${device_targets[@]}"
else
  # Reuse: the prefix and the build folder of an earlier build phase.
  step_rc=0 step_seconds=0 step_limit=0 step_log="" step_status=reused
  if [ "$dry_run" -eq 1 ]; then
    say "reuse: $prefix and $build_dir as they are"
    step_status=dry-run
  elif [ ! -f "$prefix/.gpu_check_prefix" ] || [ ! -f "$build_dir/build.ninja" ]; then
    fail_step reuse "no prefix at $prefix or no configured build folder at $build_dir: run the build phase
      first (--phase build)"
    finish
  fi
  rec_step reuse step plain
  set_run_env
fi

# check_runtime_libs NAME FILES...: executables that cannot find a library at run time (ldd prints
# "not found"); one not built is listed apart (its build step failed already).
check_runtime_libs() {
  local name=$1 f not_found=() not_built=() t0=$SECONDS
  shift
  step_rc=0 step_seconds=0 step_limit=0 step_log="" step_status=ok
  if [ "$dry_run" -eq 1 ]; then
    say "$name: ${RUN_ENV[*]:0:2} ldd $*"
    step_status=dry-run
  else
    for f in "$@"; do
      if [ ! -x "$f" ]; then
        not_built+=("${f#"$build_dir"/}")
        continue
      fi
      mapfile -t -O "${#not_found[@]}" not_found < <("${RUN_ENV[@]}" ldd "$f" 2>&1 | grep 'not found' |
        sed "s|^[[:space:]]*|$(basename "$f"): |")
    done
    if [ "${#not_found[@]}" -gt 0 ]; then step_status=failed step_rc=1; fi
    step_seconds=$((SECONDS - t0))
    say "$name: $step_status (${#not_found[@]} not found, ${#not_built[@]} not built)"
  fi
  rec_step "$name" step plain
  rec_list not_found "${not_found[@]}"
  rec_list not_built "${not_built[@]}"
}

# ---- the device phase -------------------------------------------------------------------------------
version_ge() { [ "$(printf '%s\n%s\n' "$2" "$1" | sort -V | head -n 1)" = "$2" ]; }  # version_ge A B: A >= B
if [ "$want_device" -eq 1 ]; then
  check_runtime_libs runtime_libs "${device_bins[@]}"
  # The names of each binary's [device] cases, for the per-case results (Catch2 2, else 3).
  case_lists=()
  for bin in "${device_bins[@]}"; do
    list=$logs/cases/$(basename "$bin").txt
    case_lists+=("$list")
    if [ "$dry_run" -eq 1 ]; then
      say "cases: $(printf '%q ' "${RUN_ENV[@]}" "$bin" "[device]" --list-test-names-only)> $list"
      continue
    fi
    timeout 60 "${RUN_ENV[@]}" "$bin" "[device]" --list-test-names-only >"$list" 2>&1 </dev/null || true
    if grep -q 'nrecognised' "$list"; then
      timeout 60 "${RUN_ENV[@]}" "$bin" "[device]" --list-tests --verbosity quiet >"$list" 2>&1 </dev/null || true
    fi
  done
  # ctest -L device: the <binary>_device entries (tests/CMakeLists.txt), those of the built binaries only.
  ctest_version=$(ctest --version 2>/dev/null | sed -n 's/^ctest version \([0-9.]*\).*/\1/p') || true
  limit=$(cut_limit 180)
  selector=(-L device -R "^($(IFS='|'; echo "${device_targets[*]}"))_device\$")
  ctest_cmd=(env -C "$build_dir" "${RUN_ENV[@]:1}" ctest "${selector[@]}" --output-on-failure
    --timeout "$((limit > 15 ? limit - 10 : 5))")
  junit=""
  if [ -z "$ctest_version" ] || version_ge "$ctest_version" 3.21; then  # --output-junit: CMake >= 3.21
    junit=$logs/device_tests.junit.xml
    ctest_cmd+=(--output-junit "$junit")
    if [ "$dry_run" -eq 0 ]; then rm -f "$junit"; fi
  fi
  if [ -z "$ctest_version" ] || version_ge "$ctest_version" 3.17; then ctest_cmd+=(--no-tests=error); fi
  run_step device_tests 180 "${ctest_cmd[@]}"
  rec_step device_tests tests ctest
  rec selector "ctest ${selector[*]}"
  rec junit "$junit"
  rec_list command "${ctest_cmd[@]}"
  rec_list binaries "${device_targets[@]}"
  rec_list case_lists "${case_lists[@]}"
fi

# ---- the bench phase --------------------------------------------------------------------------------
if [ "$want_bench" -eq 1 ]; then
  if [ "$no_build" -eq 1 ]; then
    step_rc=0 step_seconds=0 step_limit=0 step_log="" step_status=reused
    if [ "$dry_run" -eq 1 ]; then step_status=dry-run; fi
    say "bench_build: --no-build, the targets as they are: ${bench_targets[*]}"
  else
    run_step bench_build 240 cmake --build "$build_dir" --parallel "$jobs" --target "${bench_targets[@]}" -- -k 0
  fi
  rec_step bench_build step build
  rec_list targets "${bench_targets[@]}"
  check_runtime_libs bench_runtime_libs "${bench_bins[@]}"
  # One loop over the table: name | limit_s | when | rows | keep | command.
  for row in "${bench_rows[@]}"; do
    IFS='|' read -r name limit when rows keep cmdline <<<"$row"
    name=$(trim "$name") limit=$(trim "$limit") when=$(trim "$when") rows=$(trim "$rows") keep=$(trim "$keep")
    read -ra words <<<"$cmdline"
    cmd=()
    for w in "${words[@]}"; do
      w=${w//'{build}'/$build_dir}
      w=${w//'{root}'/$root}
      w=${w//'{threads}'/$(nproc)}
      w=${w//'{jobs}'/$jobs}
      w=${w//'{nccl}'/${nccl_dir:-<nvidia-nccl>}}
      cmd+=("$w")
    done
    keeps=()
    if [ "$keep" != - ]; then IFS=, read -ra keeps <<<"$keep"; fi
    if [ "$when" = nccl ] && [ -z "$nccl_dir" ] && [ "$dry_run" -eq 0 ]; then
      step_rc=0 step_seconds=0 step_limit=0 step_log=""
      say "$name: not applicable (the wheel ships no nvidia-nccl headers)"
      rec_step "$name" bench plain not-applicable
      rec reason "no include/nccl.h in the wheel's nvidia packages (nvidia-nccl)"
    else
      # The project's executables run with the prefix's libraries; other commands (the NCCL build's
      # cmake) with the host's own.
      if [[ "${words[0]}" == '{build}/'* ]]; then cmd=("${RUN_ENV[@]}" "${cmd[@]}"); fi
      run_step "$name" "$limit" "${cmd[@]}"
      rec_step "$name" bench bench
    fi
    rec_list command "${cmd[@]}"
    rec_list keep "${keeps[@]}"
    rec rows "$rows"
    rec when "$when"
  done
fi

finish
