#!/usr/bin/env bash
# The build matrix (CONTRIBUTING.md): builds the project and runs its default test suite in Debian
# roots made with debootstrap from Debian's mirror, one per libtorch the project supports:
#
#   bookworm      Debian 12, libtorch 1.13 (CPU), GCC 12, Catch2 2       -- what CI runs
#   trixie        Debian 13, libtorch 2.6 (CPU), GCC 14, Catch2 3
#   forky         Debian testing, libtorch 2.14 (CPU), GCC 16, Catch2 3, Eigen 5 (C++20)
#   trixie-cuda   Debian 13, libtorch-cuda 2.6, CUDA 12.4, NCCL 2.22, FLEXMAP_WITH_NCCL=ON (no GPU
#                 here: the [device] tests say so and run on the CPU)
#
#   scripts/matrix.sh                   every root, then the summary table
#   scripts/matrix.sh --root forky      one root (repeat --root for several)
#   scripts/matrix.sh --prepare         make the roots and install their packages, build nothing
#   scripts/matrix.sh --list            the roots and their package lists
#   scripts/matrix.sh --commit REV      test commit REV (default HEAD)
#
# Each root runs exactly the README's test command, `bash scripts/test.sh`, with its own package
# list (third_party/debian_packages*.txt, FLEXMAP_PACKAGE_LIST). The roots, their build folders and
# one shared ccache live outside the source tree, in $FLEXMAP_MATRIX_DIR (default
# /var/cache/flexmap-matrix), and are reused by later runs: a root is made once (debootstrap, then
# its packages), a rerun only installs what its list gained and builds incrementally. What is tested
# is a commit, not the work tree: a clone of it in $FLEXMAP_MATRIX_DIR/source, bind-mounted read-only
# at /src in each root (so the tree can change while the matrix runs; uncommitted changes are not
# tested, and the run says so). Needs root, debootstrap and about 30 GB of disk.
# Logs: $FLEXMAP_MATRIX_DIR/logs/<root>.log (trixie-cuda: also <root>.device.log, its [device]
# cases saying that no GPU is present); the summary: $FLEXMAP_MATRIX_DIR/summary.md.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
matrix_dir=${FLEXMAP_MATRIX_DIR:-/var/cache/flexmap-matrix}
mirror=${FLEXMAP_MATRIX_MIRROR:-http://deb.debian.org/debian}
all_roots=(bookworm trixie forky trixie-cuda)

# ---- the roots: suite, debootstrap script, components, package list, configure arguments -------
suite_of() { case $1 in bookworm) echo bookworm ;; trixie|trixie-cuda) echo trixie ;; forky) echo forky ;; esac; }
# bookworm's debootstrap has no script for forky; the sid script makes any testing suite.
script_of() { case $1 in forky) echo sid ;; *) suite_of "$1" ;; esac; }
components_of() { case $1 in trixie-cuda) echo main,contrib,non-free,non-free-firmware ;; *) echo main ;; esac; }
packages_of() {
  case $1 in
    bookworm) echo third_party/debian_packages.txt ;;
    *) echo "third_party/debian_packages_${1//-/_}.txt" ;;
  esac
}
cmake_args_of() { case $1 in trixie-cuda) echo "-DFLEXMAP_WITH_NCCL=ON" ;; *) echo "" ;; esac; }

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2; exit 2; }
roots=()
prepare_only=0
commit=HEAD
while [ $# -gt 0 ]; do
  case $1 in
    --root) [ $# -ge 2 ] || usage
            case " ${all_roots[*]} " in *" $2 "*) roots+=("$2") ;; *) echo "matrix: unknown root '$2' (roots: ${all_roots[*]})" >&2; exit 2 ;; esac
            shift 2 ;;
    --prepare) prepare_only=1; shift ;;
    --commit) [ $# -ge 2 ] || usage; commit=$2; shift 2 ;;
    --list) for r in "${all_roots[@]}"; do printf '%-12s %-8s %-40s %s\n' "$r" "$(suite_of "$r")" "$(packages_of "$r")" "$(cmake_args_of "$r")"; done; exit 0 ;;
    -h|--help) usage ;;
    *) echo "matrix: unknown argument '$1'" >&2; usage ;;
  esac
done
[ ${#roots[@]} -gt 0 ] || roots=("${all_roots[@]}")
[ "$(id -u)" -eq 0 ] || { echo "matrix: needs root (debootstrap, chroot, bind mounts)" >&2; exit 2; }
command -v debootstrap >/dev/null || { echo "matrix: debootstrap not found (apt-get install debootstrap)" >&2; exit 2; }
rev=$(git -C "$repo" rev-parse --verify --quiet "$commit^{commit}") ||
  { echo "matrix: '$commit' is not a commit of $repo" >&2; exit 2; }

# ---- the source: a clone of the commit, kept until the next run ---------------------------------
# The same path (/src) in every run keeps the roots' build folders and the ccache valid.
src=$matrix_dir/source
mkdir -p "$matrix_dir"
if [ ! -d "$src/.git" ]; then rm -rf "$src"; git clone --quiet --no-checkout "$repo" "$src"; fi
git -C "$src" fetch --quiet "$repo" "$rev"
git -C "$src" checkout --quiet --force --detach "$rev"
git -C "$src" clean --quiet -fdx
git -C "$repo" diff --quiet HEAD 2>/dev/null ||
  echo "matrix: the work tree has uncommitted changes; they are not tested (commit $(git -C "$repo" rev-parse --short "$rev"))"
mkdir -p "$matrix_dir/roots" "$matrix_dir/logs" "$matrix_dir/ccache"

# ---- mounts: /proc, /sys, /dev, the source and the cache; always undone ------------------------
mounted=()
mount_in() {  # mount_in ROOT: the mounts a build and its tests need
  local root=$1
  mkdir -p "$root/src" "$root/ccache"
  mount -t proc proc "$root/proc" && mounted+=("$root/proc")
  mount --rbind /sys "$root/sys" && mount --make-rslave "$root/sys" && mounted+=("$root/sys")
  mount --rbind /dev "$root/dev" && mount --make-rslave "$root/dev" && mounted+=("$root/dev")
  mount --bind "$src" "$root/src" && mount -o remount,bind,ro "$root/src" && mounted+=("$root/src")
  mount --bind "$matrix_dir/ccache" "$root/ccache" && mounted+=("$root/ccache")
  cp -L /etc/resolv.conf "$root/etc/resolv.conf"
}
unmount_all() {
  local i
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount -R "${mounted[i]}" 2>/dev/null || umount -lR "${mounted[i]}" || true; done
  mounted=()
}
trap unmount_all EXIT
trap 'exit 130' INT TERM

in_root() {  # in_root ROOT COMMAND...: a clean environment inside ROOT
  local root=$1; shift
  chroot "$root" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin CCACHE_DIR=/ccache CCACHE_MAXSIZE=30G \
    DEBIAN_FRONTEND=noninteractive "$@"
}

# ---- one root ----------------------------------------------------------------------------------
make_root() {  # make_root NAME: debootstrap into a temporary folder, renamed when complete
  local name=$1 root=$matrix_dir/roots/$1
  [ -f "$root/.flexmap-root" ] && return 0
  local tmp=$root.partial
  rm -rf "$tmp"
  echo "matrix: $name: debootstrap $(suite_of "$name") ($(components_of "$name")) from $mirror"
  debootstrap --variant=minbase --components="$(components_of "$name")" \
    "$(suite_of "$name")" "$tmp" "$mirror" "/usr/share/debootstrap/scripts/$(script_of "$name")"
  # deb822 sources with the same components (debootstrap writes main only)
  rm -f "$tmp/etc/apt/sources.list"
  printf 'Types: deb\nURIs: %s\nSuites: %s\nComponents: %s\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    "$mirror" "$(suite_of "$name")" "$(components_of "$name" | tr , ' ')" >"$tmp/etc/apt/sources.list.d/debian.sources"
  touch "$tmp/.flexmap-root"
  mv "$tmp" "$root"
}

run_root() {  # run_root NAME: root, packages, build and tests; writes $matrix_dir/results/NAME
  local name=$1 root=$matrix_dir/roots/$1 log=$matrix_dir/logs/$1.log
  local t0 t1 t2 t3 status=0
  t0=$(date +%s)
  make_root "$name" >"$log" 2>&1 || { tail -20 "$log"; return 1; }
  # No recommends in the roots. The mirror may serve a Release file past its Valid-Until date (a
  # snapshot of testing): apt would refuse it and keep stale lists.
  printf 'APT::Install-Recommends "false";\nAPT::Install-Suggests "false";\nAcquire::Check-Valid-Until "false";\n' \
    >"$root/etc/apt/apt.conf.d/90flexmap"
  mount_in "$root"
  t1=$(date +%s)
  (  # a subshell: a failed step ends the phase (set -e does not apply left of ||)
    if [ "$name" = trixie-cuda ]; then
      # cuDNN: Debian's nvidia-cudnn downloads it from NVIDIA in its postinst, which fails without
      # internet. A stand-in package of that name provides libcudnn.so.9 built from the symbols
      # libtorch_cuda.so imports (scripts/matrix/cudnn_stand_in.sh): enough to link and load, and
      # each function aborts with a message if ever called (there is no GPU in the root anyway).
      in_root "$root" bash /src/scripts/matrix/cudnn_stand_in.sh || exit
    fi
    in_root "$root" env FLEXMAP_PACKAGE_LIST="$(packages_of "$name")" bash /src/scripts/install_deps.sh
  ) >>"$log" 2>&1 || status=$?
  t2=$(date +%s)
  if [ $status -eq 0 ] && [ $prepare_only -eq 0 ]; then
    echo "matrix: $name: $(date -u +%FT%TZ): scripts/test.sh (commit $rev at /src, build in /build)" >>"$log"
    in_root "$root" env FLEXMAP_PACKAGE_LIST="$(packages_of "$name")" FLEXMAP_BUILD_DIR=/build \
      FLEXMAP_CMAKE_ARGS="$(cmake_args_of "$name")" bash -c 'cd /src && bash scripts/test.sh' >>"$log" 2>&1 || status=$?
  fi
  if [ $prepare_only -eq 0 ] && [ "$name" = trixie-cuda ] && [ -x "$root/build/tests/training/test_training" ]; then
    # No GPU in the root: the [device] cases ran on the CPU and must say why (checked whatever the
    # suite's result; its status is kept when it failed).
    local device_log=$matrix_dir/logs/$name.device.log device_status=0
    in_root "$root" sh -c 'cd /build && ctest -R "^test_training_device$" -V' >"$device_log" 2>&1 || device_status=$?
    grep -q 'a CUDA build of libtorch and no GPU is present' "$device_log" ||
      { echo "matrix: $name: the [device] cases did not say that no GPU is present ($device_log)" >>"$log"; device_status=1; }
    [ $status -ne 0 ] || status=$device_status
  fi
  t3=$(date +%s)
  # the figures of the table, read in the root
  local torch compiler cuda tests skipped
  torch=$(in_root "$root" sh -c "dpkg-query -W -f '\${Version}' libtorch-dev libtorch-cuda-dev 2>/dev/null" || true)
  compiler=$(in_root "$root" sh -c 'g++ -dumpfullversion 2>/dev/null' || true)
  cuda=$(in_root "$root" sh -c 'nvcc --version 2>/dev/null | sed -n "s/.*release \([0-9.]*\).*/\1/p"' || true)
  tests=$(sed -n 's/^[0-9]*% tests passed, \([0-9]*\) tests\{0,1\} failed out of \([0-9]*\).*/\2 \1/p' "$log" | tail -1)
  skipped=$(grep -c 'Skipped \| Not Run' "$log" || true)
  unmount_all
  mkdir -p "$matrix_dir/results"
  printf '%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s\n' "$name" "${rev:0:10}" "${torch:--}" "GCC ${compiler:--}" "${cuda:--}" \
    "${tests:-- -}" "$skipped" "$((t1 - t0))" "$((t2 - t1))" "$((t3 - t2))" "$status" >"$matrix_dir/results/$name"
  return $status
}

failed=0
for r in "${roots[@]}"; do
  echo "matrix: ---- $r ($(packages_of "$r"))"
  if run_root "$r"; then echo "matrix: $r: passed"; else echo "matrix: $r: FAILED (log: $matrix_dir/logs/$r.log)"; tail -25 "$matrix_dir/logs/$r.log" | sed 's/^/  /'; failed=1; fi
done

# ---- the summary ------------------------------------------------------------------------------
{
  echo "| root | commit | libtorch | compiler | CUDA | tests passed | failed | skipped | debootstrap (s) | packages (s) | build + tests (s) | result |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
  for r in "${roots[@]}"; do
    [ -f "$matrix_dir/results/$r" ] || continue
    IFS='|' read -r name tested torch compiler cuda tests skipped made packages build status <"$matrix_dir/results/$r"
    read -r total nfail <<<"$tests"
    passed=-; [ "$total" != - ] && passed=$((total - nfail))
    printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$name" "$tested" "$torch" "$compiler" "$cuda" \
      "$passed" "$nfail" "$skipped" "$made" "$packages" "$build" "$([ "$status" = 0 ] && echo passed || echo "FAILED ($status)")"
  done
} | tee "$matrix_dir/summary.md"
exit $failed
