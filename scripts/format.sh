#!/usr/bin/env bash
# Applies .clang-format to every C++ file git tracks. Usage: bash scripts/format.sh [--check]
#   --check  change nothing; list the files clang-format would change and exit 1 if there are any
#            (the test format.clang_format).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
clang_format="$(command -v clang-format-14 || true)"
if [ -z "$clang_format" ]; then
  echo "format.sh: clang-format-14 is missing (bash scripts/install-deps.sh installs it)" >&2
  exit 1
fi
cd "$root"
mapfile -d '' files < <(git ls-files -z -- '*.cpp' '*.h')
if [ "${#files[@]}" = 0 ]; then
  echo "format.sh: git lists no C++ files under $root" >&2
  exit 1
fi
case "${1:-}" in
  "") "$clang_format" -i "${files[@]}" ;;
  --check)
    # One clang-format for all files: its -Werror diagnostics name each file it would change.
    report="$("$clang_format" --dry-run -Werror "${files[@]}" 2>&1)" && status=0 || status=$?
    if [ "$status" != 0 ]; then
      unformatted="$(printf '%s\n' "$report" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*/\1/p' | sort -u | tr '\n' ' ')"
      echo "format.sh: files differ from .clang-format (bash scripts/format.sh fixes them): ${unformatted:-$report}" >&2
      exit 1
    fi
    echo "format.sh: all ${#files[@]} files follow .clang-format" ;;
  *) echo "usage: bash scripts/format.sh [--check]" >&2; exit 2 ;;
esac
