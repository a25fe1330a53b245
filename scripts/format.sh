#!/usr/bin/env bash
# Formats the project's C++ files with .clang-format (CONTRIBUTING.md).
#   scripts/format.sh           rewrite every tracked .h / .cpp in place
#   scripts/format.sh --check   change nothing; list the files that are not formatted, exit 1 if any;
#                               exit 77 (the format_check test: skipped) when clang-format is not the
#                               release that defines the tree's style (FLEXMAP_CLANG_FORMAT_MAJOR, 14:
#                               Debian 12's), as in the build matrix's newer roots (scripts/matrix.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
export CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
command -v "$CLANG_FORMAT" >/dev/null || { echo "format.sh: $CLANG_FORMAT not found (apt install clang-format)" >&2; exit 2; }
pinned=${FLEXMAP_CLANG_FORMAT_MAJOR:-14}
list() { git ls-files -z -- 'flexmap/*.h' 'flexmap/*.cpp' 'apps/*.cpp' 'bench/*.h' 'bench/*.cpp' 'tests/*.h' 'tests/*.cpp' 'cmake/*.cpp'; }
case "${1:-}" in
  "") list | xargs -0 -P 2 -n 16 "$CLANG_FORMAT" -i ;;
  --check)
    major=$("$CLANG_FORMAT" --version | sed -n 's/.*clang-format version \([0-9]*\).*/\1/p')
    if [ "$major" != "$pinned" ]; then
      echo "format.sh: skipped: $CLANG_FORMAT is release ${major:-?}; the tree's style is clang-format $pinned's (releases format differently)"
      exit 77
    fi
    # One line per unformatted file; xargs exits non-zero when any check failed.
    if list | xargs -0 -P 2 -n 1 sh -c '"$CLANG_FORMAT" "$1" | cmp -s - "$1" || { echo "not formatted: $1"; exit 1; }' sh; then
      echo "format.sh: $(list | tr -cd '\0' | wc -c) files formatted"
    else
      exit 1
    fi ;;
  *) echo "usage: scripts/format.sh [--check]" >&2; exit 2 ;;
esac
