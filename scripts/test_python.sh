#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest) against a release build's CLI and
# trace_batch_reference: makes a venv from /usr/bin/python3 (with Debian's numpy and pyopenvdb) under
# BUILD_DIR, installs python/requirements.txt and the package (`pip install .`) into it, runs pytest.
# Usage: scripts/test_python.sh [BUILD_DIR]   (default: build; it must be a built release tree)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$(cd "${1:-$root/build}" && pwd)"
venv="$build_dir/python-venv"

[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/python/requirements.txt"
# The build requirements are in the venv already: no isolated build environment to download, and a
# build directory kept under BUILD_DIR for the next run.
launcher=()
command -v ccache >/dev/null && launcher=(--config-settings=cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache)
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps \
  --config-settings=build-dir="$build_dir/python-wheel" "${launcher[@]}" "$root"
cd "$root/python/tests"
RELIEFDF_BUILD_DIR="$build_dir" "$venv/bin/python" -m pytest -q -p no:cacheprovider .
