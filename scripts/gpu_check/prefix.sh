#!/usr/bin/env bash
# The gpu_check prefix (docs/gpu_check.md, "The prefix and the build"): unpacks the .debs that
# scripts/fetch_gpu_debs.sh downloaded into PREFIX with dpkg-deb -x, does by hand what the packages'
# maintainer scripts would do (the BLAS / LAPACK alternatives), adds the stand-in libraries, the
# OpenCV module filter and the pkg-config wrapper, then checks the prefix on this host. Prints what
# it does and every problem; exits 1 on the first failing part.
#   scripts/gpu_check/prefix.sh DEBS PREFIX
# scripts/gpu_check.sh runs it as its `prefix` step and sources it for lib_dirs.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ARCH_LIB=usr/lib/x86_64-linux-gnu  # where Debian's amd64 packages put their libraries
# The libraries every GPU host has (fetch_gpu_debs.sh sources this list); check_host_versions checks them.
HOST_LIBS=(ld-linux-x86-64.so.2 libc.so.6 libm.so.6 libpthread.so.0 libdl.so.2 librt.so.1 libresolv.so.2
  libstdc++.so.6 libgcc_s.so.1 libz.so.1)

# lib_dirs PREFIX: the prefix's library folders, ':'-separated (LD_LIBRARY_PATH, -rpath-link).
lib_dirs() {
  local dirs=$1/$ARCH_LIB
  # Debian 12 is usr-merged, but a package may still ship /lib/x86_64-linux-gnu.
  if [ -d "$1/lib/x86_64-linux-gnu" ]; then dirs+=:$1/lib/x86_64-linux-gnu; fi
  echo "$dirs"
}

# unpack_prefix DEBS PREFIX: the .debs unpacked into PREFIX (emptied first, but only a folder this
# script made, which holds .gpu_check_prefix, or an empty one), with the alternatives' links, the
# stand-ins, the OpenCV module filter and the pkg-config wrapper.
unpack_prefix() {
  local debs=$1 prefix=$2 deb soname
  local libdir=$prefix/$ARCH_LIB
  if [ -n "$(ls -A "$prefix" 2>/dev/null)" ] && [ ! -f "$prefix/.gpu_check_prefix" ]; then
    echo "prefix: $prefix is not empty and was not made by gpu_check: not touching it"
    return 1
  fi
  rm -rf "$prefix"
  mkdir -p "$prefix"
  touch "$prefix/.gpu_check_prefix"
  for deb in "$debs"/*.deb; do dpkg-deb -x "$deb" "$prefix"; done
  echo "prefix: unpacked $(find "$debs" -maxdepth 1 -name '*.deb' | wc -l) packages into $prefix"
  # liblapack3 / libblas3 install into lapack/ and blas/; their postinst (update-alternatives) links
  # liblapack.so.3 and libblas.so.3, the names opencv_core needs.
  ln -sf lapack/liblapack.so.3 "$libdir/liblapack.so.3"
  ln -sf blas/libblas.so.3 "$libdir/libblas.so.3"
  # The stand-ins for the libraries imgcodecs links but FlexMap never calls (make_stubs.py).
  mkdir -p "$prefix/flexmap_stubs"
  for soname in $(python3 "$here/make_stubs.py" "$debs/stubs.txt" "$prefix/flexmap_stubs"); do
    "${CC:-cc}" -shared -fPIC -O1 -o "$libdir/$soname" -Wl,-soname,"$soname" "$prefix/flexmap_stubs/$soname.c"
    echo "prefix: stand-in $soname"
  done
  cp "$here/OpenCVModules-zz-flexmap.cmake" "$libdir/cmake/opencv4/"
  mkdir -p "$prefix/flexmap_bin"
  cp "$here/pkg-config" "$prefix/flexmap_bin/pkg-config"
  chmod +x "$prefix/flexmap_bin/pkg-config"
}

# check_host_versions PREFIX: the symbol versions that the prefix's libraries need from the host's
# glibc, libstdc++, libgcc_s and zlib must be defined by the host's copies (Debian 12 is newer than
# most hosts). Prints what is missing; fails if anything is.
check_host_versions() {
  local prefix=$1 ldconfig soname ver hostlib bad=0
  ldconfig=$(command -v ldconfig || echo /sbin/ldconfig)
  local -A need=()
  while read -r soname ver; do
    need[$soname]+="$ver "
  done < <(find "$prefix/$ARCH_LIB" -name '*.so*' -type f -exec readelf -V -W {} + 2>/dev/null | awk '
    /^File: / {needs = 0; next}  # readelf names each file when given several
    /^Version needs section/ {needs = 1; next}
    /^Version (definition|symbols) section/ {needs = 0}
    needs && /File: / {file = $0; sub(/.*File: /, "", file); sub(/ .*/, "", file)}
    needs && /Name: / {name = $0; sub(/.*Name: /, "", name); sub(/ .*/, "", name); print file, name}' | sort -u)
  for soname in "${HOST_LIBS[@]}"; do
    [ -n "${need[$soname]:-}" ] || continue
    hostlib=$("$ldconfig" -p 2>/dev/null | awk -v n="$soname" '$1 == n && /x86-64/ && !found {print $NF; found = 1}')
    if [ -z "$hostlib" ]; then
      echo "prefix: $soname: not found on this host (ldconfig -p), the Debian 12 libraries need it"
      bad=1
      continue
    fi
    local have missing=()
    have=" $(readelf -V -W "$hostlib" | awk '/^Version definition section/ {d = 1; next}
      /^Version (needs|symbols) section/ {d = 0}
      d && /Name: / {n = $0; sub(/.*Name: /, "", n); sub(/ .*/, "", n); printf "%s ", n}') "
    for ver in ${need[$soname]}; do
      case "$have" in *" $ver "*) ;; *) missing+=("$ver") ;; esac
    done
    if [ "${#missing[@]}" -gt 0 ]; then
      echo "prefix: this host's $soname ($hostlib) lacks ${missing[*]}, which the Debian 12 libraries need"
      bad=1
    fi
  done
  if [ "$bad" -ne 0 ]; then
    echo "prefix: Debian 12's libraries need glibc >= 2.34 and a libstdc++ of GCC >= 12 (GLIBCXX_3.4.30) at"
    echo "run time; this host has $(ldd --version 2>/dev/null | sed -n 1p): use a newer host (Ubuntu 22.04 /"
    echo "24.04, Debian 12) or a container of one"
  else
    echo "prefix: the host's glibc, libstdc++, libgcc_s and zlib define every version the packages need"
  fi
  return "$bad"
}

# check_prefix PREFIX: every library FlexMap links loads from the prefix, every symbol resolves
# (ldd -r relocates like the loader), pkg-config works and OpenCV reads and writes PNG and JPEG with
# the stand-ins in place (codec_check.cpp). Prints the problems; fails if there are any.
check_prefix() {
  local prefix=$1 lib out bad=0
  local libdir=$prefix/$ARCH_LIB dirs
  dirs=$(lib_dirs "$prefix")
  for lib in libopencv_core.so libopencv_imgproc.so libopencv_imgcodecs.so libyaml-cpp.so libspdlog.so \
    libfmt.so libgeos_c.so liblz4.so; do
    if ! out=$(LD_LIBRARY_PATH=$dirs ldd -r "$libdir/$lib" 2>&1) || grep -E 'not found|undefined symbol' <<<"$out"; then
      echo "prefix: ldd -r $lib failed:"
      echo "$out"
      bad=1
    fi
  done
  echo "prefix: ldd -r of the 8 libraries FlexMap links: $([ "$bad" -eq 0 ] && echo ok || echo FAILED)"
  if ! "$prefix/flexmap_bin/pkg-config" --cflags --libs liblz4; then bad=1; fi
  local dir=$prefix/flexmap_stubs
  if ! "${CXX:-c++}" -std=c++17 -O1 -isystem "$prefix/usr/include/opencv4" "$here/codec_check.cpp" -o "$dir/codec_check" \
    -L"$libdir" -lopencv_imgcodecs -lopencv_imgproc -lopencv_core -Wl,-rpath-link,"$dirs" ||
    ! LD_LIBRARY_PATH=$dirs "$dir/codec_check" "$dir"; then
    bad=1
  fi
  return "$bad"
}

prefix_main() {
  set -euo pipefail
  if [ $# -ne 2 ]; then
    echo "usage: scripts/gpu_check/prefix.sh DEBS PREFIX" >&2
    return 2
  fi
  local debs=$1 prefix
  prefix=$(realpath -m "$2")
  unpack_prefix "$debs" "$prefix"
  check_host_versions "$prefix"  # first: on too old a host the loader checks below fail less clearly
  check_prefix "$prefix"
  echo "prefix: ready"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then prefix_main "$@"; fi
