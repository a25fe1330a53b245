#!/usr/bin/env bash
# Runs inside the build matrix's trixie-cuda root (scripts/matrix.sh), before its packages are
# installed. libtorch-cuda-2.6 depends on nvidia-cudnn, whose postinst downloads cuDNN from NVIDIA:
# that fails without internet, and libtorch_cuda.so then lacks libcudnn.so.9. This installs a
# stand-in package named nvidia-cudnn instead (version: the archive's plus "+flexmap.stand.in.N",
# held), holding a libcudnn.so.9 built from the symbols that the package's libraries needing it
# (libtorch_cuda.so, and libtorch_python.so for python3-torch-cuda) import, each of which prints its
# name and aborts if ever called. It is enough to link and to load them; it is never enough to run
# cuDNN, which the root (no GPU) never does. Idempotent; an older stand-in (another N) is replaced.
set -euo pipefail
generation=flexmap.stand.in.2  # .2: libtorch_python.so's imports too (Python's `import torch`)
if dpkg-query -W -f '${Version}' nvidia-cudnn 2>/dev/null | grep -q "+$generation\$"; then
  echo "cudnn_stand_in: nvidia-cudnn $(dpkg-query -W -f '${Version}' nvidia-cudnn) already installed"
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
# The real package, where an earlier install got that far (its postinst failed): out first.
if dpkg-query -W -f '${Status}' nvidia-cudnn 2>/dev/null | grep -qv 'not-installed'; then
  apt-mark unhold nvidia-cudnn >/dev/null
  echo "cudnn_stand_in: removing nvidia-cudnn ($(dpkg-query -W -f '${Version} ${Status}' nvidia-cudnn))"
  dpkg --purge --force-depends nvidia-cudnn
fi
apt-get update -q
tools=()
for p in gcc libc6-dev binutils; do
  dpkg-query -W -f '${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || tools+=("$p")
done
[ ${#tools[@]} -eq 0 ] || apt-get install -y -q "${tools[@]}"
work=$(mktemp -d)
chmod 755 "$work"  # apt's download sandbox (user _apt) writes there
trap 'rm -rf "$work"' EXIT
cd "$work"
# libtorch-cuda-2.6's .deb: apt's cache when an earlier install downloaded it, else the mirror.
deb=$(ls /var/cache/apt/archives/libtorch-cuda-2.6_*.deb 2>/dev/null | tail -1 || true)
if [ -z "$deb" ]; then
  apt-get download -q libtorch-cuda-2.6
  deb=$(ls "$work"/libtorch-cuda-2.6_*.deb)
fi
mkdir extracted
dpkg-deb --fsys-tarfile "$deb" | tar -x -C extracted --wildcards './usr/lib/*/*.so*'
# The package's libraries that need libcudnn.so.9 (files, not their links).
libs=()
while IFS= read -r -d '' f; do
  objdump -p "$f" 2>/dev/null | awk '$1 == "NEEDED" { print $2 }' | grep -qx 'libcudnn.so.9' && libs+=("$f")
done < <(find extracted -type f -name '*.so*' -print0 | sort -z)
[ ${#libs[@]} -gt 0 ] ||
  { echo "cudnn_stand_in: no library of $deb needs libcudnn.so.9 any more: the stand-in is not needed" >&2; exit 1; }
grep -q 'libtorch_cuda\.so' <<<"${libs[*]}" || { echo "cudnn_stand_in: libtorch_cuda.so does not need libcudnn.so.9" >&2; exit 1; }
# Undefined dynamic symbols named cudnn*, over those libraries: "<symbol> <version or empty>"
for f in "${libs[@]}"; do
  objdump -T "$f" | awk '$3 == "*UND*" && $NF ~ /^cudnn/ { v = ($(NF-1) ~ /^\(?libcudnn|^\(?CUDNN/) ? $(NF-1) : ""; gsub(/[()]/, "", v); print $NF, v }'
done | sort -u >symbols.txt
count=$(wc -l <symbols.txt)
[ "$count" -gt 0 ] || { echo "cudnn_stand_in: found no cudnn symbols in ${libs[*]}" >&2; exit 1; }
names=$(for f in "${libs[@]}"; do basename "$f"; done | paste -sd ' ')
{
  echo '#include <stdio.h>'
  echo '#include <stdlib.h>'
  echo 'static void flexmap_cudnn_stand_in(const char* f) {'
  echo '  fprintf(stderr, "libcudnn.so.9 stand-in (FlexMap build matrix): %s was called; this root has no cuDNN\n", f);'
  echo '  abort();'
  echo '}'
  while read -r sym _; do echo "void $sym(void) { flexmap_cudnn_stand_in(\"$sym\"); }"; done <symbols.txt
} >stand_in.c
# The version nodes they ask for (cuDNN 9: one, "libcudnn.so.9"); symbols it imports
# without a version go into the first node (an unversioned reference binds to the default version).
awk 'NF == 2 { if (!($2 in n)) order[++k] = $2; n[$2] = n[$2] " " $1 ";" }
     NF == 1 { plain = plain " " $1 ";" }
     END { for (i = 1; i <= k; i++) print order[i] " { global:" n[order[i]] (i == 1 ? plain " local: *;" : "") " };" }' \
  symbols.txt >stand_in.map
map_args=()
[ -s stand_in.map ] && map_args=(-Wl,--version-script=stand_in.map)
version=$(apt-cache policy nvidia-cudnn | sed -n 's/^ *Candidate: //p')
[ -n "$version" ] && [ "$version" != "(none)" ] || version=9.0.0
mkdir -p pkg/DEBIAN pkg/usr/lib/x86_64-linux-gnu
gcc -shared -fPIC -O1 -Wl,-soname,libcudnn.so.9 "${map_args[@]}" stand_in.c \
  -o pkg/usr/lib/x86_64-linux-gnu/libcudnn.so.9
ln -s libcudnn.so.9 pkg/usr/lib/x86_64-linux-gnu/libcudnn.so
cat >pkg/DEBIAN/control <<CONTROL
Package: nvidia-cudnn
Version: $version+$generation
Architecture: amd64
Maintainer: FlexMap C++ build matrix <root@localhost>
Provides: libcudnn.so, libcudnn.so.9, libcudnn-dev
Section: libs
Priority: optional
Description: stand-in libcudnn.so.9 for linking and loading libtorch_cuda.so
 Built by scripts/matrix/cudnn_stand_in.sh from the $count cudnn symbols imported by $names;
 each aborts with its name when called. Not cuDNN.
CONTROL
dpkg-deb --build --root-owner-group pkg nvidia-cudnn-stand-in.deb >/dev/null
dpkg -i nvidia-cudnn-stand-in.deb
apt-mark hold nvidia-cudnn
dpkg --configure -a  # what waited for nvidia-cudnn after a failed install of the real one
echo "cudnn_stand_in: nvidia-cudnn $version+$generation installed ($count symbols of $names; $(wc -l <stand_in.map) version nodes)"
