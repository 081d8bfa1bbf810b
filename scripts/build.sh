#!/usr/bin/env bash
# Installs the dependencies (Debian 12, and the tests' Node packages into BUILD_DIR/node) and builds reliefdf.
# Usage: scripts/build.sh [BUILD_DIR] [extra CMake arguments...]   (default BUILD_DIR: build)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
shift || true

bash "$root/scripts/install-deps.sh"
bash "$root/scripts/node_deps.sh" "$build_dir"
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" "$@" >/dev/null
cmake --build "$build_dir" --parallel "$(nproc)"
