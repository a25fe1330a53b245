#!/usr/bin/env bash
# Installs every Debian package FlexMap C++ needs, as listed in third_party/debian_packages.txt
# (one package per line; '#' starts a comment; versions and purposes: third_party/README.md).
# FLEXMAP_PACKAGE_LIST names another list, relative to the repository (the build matrix's roots:
# third_party/debian_packages_<root>.txt, scripts/matrix.sh).
# Idempotent: packages that are already installed are left alone, and apt-get update runs only
# when something is missing.
set -euo pipefail

cd "$(dirname "$0")/.."
list=${FLEXMAP_PACKAGE_LIST:-third_party/debian_packages.txt}
if [ ! -f "$list" ]; then
  echo "install_deps: package list $list not found" >&2
  exit 1
fi

PACKAGES=()
while IFS= read -r line || [ -n "$line" ]; do
  read -ra words <<<"${line%%#*}"  # drop the comment, split on blanks (a blank line gives none)
  PACKAGES+=("${words[@]}")
done <"$list"

if [ "${#PACKAGES[@]}" -eq 0 ]; then
  echo "install_deps: $list lists no packages" >&2
  exit 1
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  SUDO="sudo"
fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install_deps: done"
