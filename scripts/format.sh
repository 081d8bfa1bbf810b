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
    unformatted=()
    for f in "${files[@]}"; do
      "$clang_format" "$f" | cmp -s - "$f" || unformatted+=("$f")
    done
    if [ "${#unformatted[@]}" != 0 ]; then
      echo "format.sh: ${#unformatted[@]} of ${#files[@]} files differ from .clang-format (bash scripts/format.sh fixes them): ${unformatted[*]}" >&2
      exit 1
    fi
    echo "format.sh: all ${#files[@]} files follow .clang-format" ;;
  *) echo "usage: bash scripts/format.sh [--check]" >&2; exit 2 ;;
esac
