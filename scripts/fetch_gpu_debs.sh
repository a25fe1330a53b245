#!/usr/bin/env bash
# Downloads the Debian 12 packages that scripts/gpu_check.sh needs on a GPU host without internet,
# as .deb files (the list: third_party/gpu_packages.txt; docs/gpu_check.md). Run it on a Debian 12
# machine that reaches Debian's mirrors: it uses `apt-get download` and installs nothing.
#   scripts/fetch_gpu_debs.sh [DIR]     DIR defaults to third_party/gpu_debs (git-ignored)
# DIR then holds:
#   *.deb         the listed packages (older .deb files there are removed first)
#   stubs.txt     "<soname> <symbol> [noop]" lines: the functions libopencv_imgcodecs takes from GDAL,
#                 GDCM and OpenEXR, which are not downloaded; the GPU check builds stand-ins from it
#                 (scripts/gpu_check/make_stubs.py)
#   MANIFEST.txt  package, version and size of every .deb, and the total
# Then it checks the set: every NEEDED library of the unpacked libraries is in the set, is a stub or
# is one of the host's base libraries (HOST_LIBS), and it prints which versions of those the set needs.
set -euo pipefail
cd "$(dirname "$0")/.."

case "${1:-}" in
  -h | --help)
    awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"  # the header
    exit 0
    ;;
  -*)
    echo "usage: scripts/fetch_gpu_debs.sh [DIR]" >&2
    exit 2
    ;;
esac
dir=${1:-third_party/gpu_debs}
list=third_party/gpu_packages.txt

# Packages libopencv_imgcodecs links but FlexMap never calls (it reads and writes PNG and JPEG only):
# they are downloaded to a temporary folder just to list the symbols the stand-ins must define.
STUBBED=(libgdal32 libgdcm3.0 libopenexr-3-1-30)
# The stand-ins abort when called, except these two, which imgcodecs calls whatever the image format
# when it builds its codec list (the GDAL decoder's constructor registers GDAL's drivers; the OpenEXR
# decoder has an Imf::Chromaticities member): they are marked "noop" and simply return. Found by
# running imwrite / imread / imencode of PNG and JPEG against logging stand-ins (docs/gpu_check.md).
NOOP_STUBS=(GDALAllRegister _ZN7Imf_3_114ChromaticitiesC1ERKN9Imath_3_14Vec2IfEES5_S5_S5_)
# HOST_LIBS: the libraries every GPU host has (glibc, GCC's runtime, zlib), whose versions
# scripts/gpu_check/prefix.sh checks there; one list for both scripts.
# shellcheck source=scripts/gpu_check/prefix.sh
source scripts/gpu_check/prefix.sh

for tool in apt-get dpkg-deb readelf nm; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "fetch_gpu_debs: $tool not found (this script runs on Debian 12 with binutils)" >&2
    exit 1
  fi
done

if ! grep -q '^12' /etc/debian_version 2>/dev/null; then
  echo "fetch_gpu_debs: warning: this is not Debian 12: apt-get downloads this system's releases" >&2
fi

PACKAGES=()  # the list, read as scripts/install_deps.sh reads debian_packages.txt
while IFS= read -r line || [ -n "$line" ]; do
  read -ra words <<<"${line%%#*}"
  PACKAGES+=("${words[@]}")
done <"$list"

# download DIR PACKAGES...: apt-get download into DIR; on failure refresh the package lists once.
download() {
  local to=$1
  shift
  if (cd "$to" && apt-get download "$@"); then return 0; fi
  echo "fetch_gpu_debs: apt-get download failed; running apt-get update once" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -q
  (cd "$to" && apt-get download "$@")
}

# needed FILE: the NEEDED sonames of an ELF file.
needed() { readelf -d "$1" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'; }

mkdir -p "$dir"
rm -f "$dir"/*.deb "$dir/stubs.txt" "$dir/MANIFEST.txt"
download "$dir" "${PACKAGES[@]}"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/root" "$tmp/stubbed/root"
for deb in "$dir"/*.deb; do dpkg-deb -x "$deb" "$tmp/root"; done

# ---- stubs.txt: what imgcodecs takes from the stubbed packages' libraries ------------------------
download "$tmp/stubbed" "${STUBBED[@]}"
for deb in "$tmp/stubbed"/*.deb; do dpkg-deb -x "$deb" "$tmp/stubbed/root"; done
imgcodecs=$(find "$tmp/root" -name 'libopencv_imgcodecs.so.*' -type f -print -quit)
if [ -z "$imgcodecs" ]; then
  echo "fetch_gpu_debs: libopencv_imgcodecs.so.* not found in the downloaded packages" >&2
  exit 1
fi
# A stand-in cannot provide versioned symbols: stop if imgcodecs asks a stubbed library for a version.
nm -D --undefined-only "$imgcodecs" | awk '$1 == "U" {print $2}' | sort -u >"$tmp/undefined.txt"
stub_sonames=()
{
  echo "# Written by scripts/fetch_gpu_debs.sh: functions $(basename "$imgcodecs") takes from libraries"
  echo "# that are not downloaded (${STUBBED[*]}); scripts/gpu_check/make_stubs.py writes stand-ins from this list."
  for soname in $(needed "$imgcodecs"); do
    lib=$(find "$tmp/stubbed/root" -name "$soname" -print -quit)
    [ -n "$lib" ] || continue
    if readelf -V -W "$imgcodecs" | grep -q "File: $soname "; then
      echo "fetch_gpu_debs: $soname gives versioned symbols to imgcodecs: it cannot be stubbed" >&2
      exit 1
    fi
    stub_sonames+=("$soname")
    nm -D --defined-only "$lib" | awk '{print $3}' | sed 's/@.*//' | sort -u >"$tmp/defined.txt"
    echo "$soname"  # a soname alone: the library exists even if imgcodecs takes nothing from it
    comm -12 "$tmp/undefined.txt" "$tmp/defined.txt" | awk -v so="$soname" -v noop=" ${NOOP_STUBS[*]} " \
      '{print so, $1 (index(noop, " " $1 " ") ? " noop" : "")}'
  done
} >"$dir/stubs.txt"
for sym in "${NOOP_STUBS[@]}"; do
  if ! grep -q " $sym noop$" "$dir/stubs.txt"; then
    echo "fetch_gpu_debs: $sym is not among the stubbed symbols any more: check NOOP_STUBS" >&2
    exit 1
  fi
done

# ---- the NEEDED closure: libraries (and the pkgconf program) must find all they load ------------
find "$tmp/root" -name '*.so*' -printf '%f\n' | sort -u >"$tmp/have.txt"
printf '%s\n' "${HOST_LIBS[@]}" "${stub_sonames[@]}" >>"$tmp/have.txt"
sort -u -o "$tmp/have.txt" "$tmp/have.txt"
lib_dirs=("$tmp/root/usr/lib")  # Debian 12 is usr-merged, but a package may still ship /lib
if [ -d "$tmp/root/lib" ]; then lib_dirs+=("$tmp/root/lib"); fi
unresolved=0
while IFS= read -r elf; do
  for soname in $(needed "$elf"); do
    if ! grep -qxF "$soname" "$tmp/have.txt"; then
      echo "fetch_gpu_debs: ${elf#"$tmp"/root/} needs $soname, which no listed package brings" >&2
      unresolved=1
    fi
  done
done < <(find "${lib_dirs[@]}" "$tmp/root/usr/bin/pkgconf" -name '*.so*' -type f -o -name pkgconf -type f)
if [ "$unresolved" -ne 0 ]; then
  echo "fetch_gpu_debs: add the packages above to $list" >&2
  exit 1
fi

# ---- what the set needs from the host's libraries (gpu_check/prefix.sh checks this on the host) -
echo "fetch_gpu_debs: newest symbol versions the packages need from the host's libraries:"
find "${lib_dirs[@]}" -name '*.so*' -type f | while IFS= read -r elf; do
  readelf -V -W "$elf" 2>/dev/null | awk '
    /^Version needs section/ {needs = 1; next}
    /^Version (definition|symbols) section/ {needs = 0}
    needs && /File: / {file = $0; sub(/.*File: /, "", file); sub(/ .*/, "", file)}
    needs && /Name: / {name = $0; sub(/.*Name: /, "", name); sub(/ .*/, "", name); print file, name}'
done | sort -u | sort -k2,2V | awk -v host="${HOST_LIBS[*]}" '
  BEGIN {split(host, h, " "); for (i in h) is_host[h[i]] = 1}
  is_host[$1] {family = $2; sub(/[0-9.]+$/, "", family); newest[$1 " " family] = $2}
  END {for (k in newest) {split(k, p, " "); line[p[1]] = line[p[1]] " " newest[k]}
       for (f in line) print "  " f ":" line[f]}' | sort

# ---- MANIFEST.txt -------------------------------------------------------------------------------
total=0
{
  echo "# Written by scripts/fetch_gpu_debs.sh from $list (package, version, bytes)"
  for deb in "$dir"/*.deb; do
    size=$(stat -c %s "$deb")
    total=$((total + size))
    printf '%-28s %-32s %9d\n' "$(dpkg-deb -f "$deb" Package)" "$(dpkg-deb -f "$deb" Version)" "$size"
  done
  printf '# total: %d files, %d bytes (%s MiB); stubs for: %s\n' "$(find "$dir" -name '*.deb' | wc -l)" "$total" \
    "$(awk -v b="$total" 'BEGIN {printf "%.1f", b / 1048576}')" "${stub_sonames[*]}"
} >"$dir/MANIFEST.txt"
tail -n 1 "$dir/MANIFEST.txt" | sed 's/^# /fetch_gpu_debs: /'
# What goes to the GPU host: the work tree (tracked and untracked files git does not ignore) and DIR.
tree=$(git ls-files -z -co --exclude-standard 2>/dev/null | du -cb --files0-from=- 2>/dev/null | tail -n 1 | cut -f1) || tree=""
if [ -n "$tree" ]; then
  echo "fetch_gpu_debs: with the work tree ($(awk -v b="$tree" 'BEGIN {printf "%.1f", b / 1048576}') MiB) that is" \
    "$(awk -v b="$((tree + $(du -sb "$dir" | cut -f1)))" 'BEGIN {printf "%.1f", b / 1048576}') MiB to copy to the GPU host"
fi
echo "fetch_gpu_debs: wrote $dir (MANIFEST.txt, stubs.txt)"
