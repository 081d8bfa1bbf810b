#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest) against a release build's CLI and
# trace_batch_reference, in the venv BUILD_DIR/python-venv (scripts/python_venv.sh).
# Usage: scripts/test_python.sh BUILD_DIR [--wheel]
#   (default)  the package as the build tree holds it (BUILD_DIR/python/package/, configured with
#              -DRELIEFDF_PYTHON_MODULE=ON -DPython_EXECUTABLE=BUILD_DIR/python-venv/bin/python):
#              the fast tier's check, with no second build of the libraries;
#   --wheel    `pip install .` into the venv first (scikit-build-core builds the libraries again,
#              statically, as a user's install does), then the tests against the installed package.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$(cd "${1:?usage: scripts/test_python.sh BUILD_DIR [--wheel]}" && pwd)"
venv="$build_dir/python-venv"
bash "$root/scripts/python_venv.sh" "$venv"
package_path=()
if [ "${2:-}" = --wheel ]; then
  # The build requirements are in the venv already: no isolated build environment to download, and
  # a build directory kept under BUILD_DIR for the next run.
  "$venv/bin/pip" install --quiet --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps \
    --config-settings=build-dir="$build_dir/python-wheel" "$root"
else
  if ! ls "$build_dir"/python/package/reliefdf/_reliefdf*.so >/dev/null 2>&1; then
    echo "test_python.sh: $build_dir has no Python module: configure it with -DRELIEFDF_PYTHON_MODULE=ON" \
         "-DPython_EXECUTABLE=$venv/bin/python, or pass --wheel" >&2
    exit 1
  fi
  "$venv/bin/pip" uninstall --quiet --yes reliefdf >/dev/null 2>&1 || true  # a wheel installed earlier would shadow it
  package_path=(env "PYTHONPATH=$build_dir/python/package")
fi
cd "$root/python/tests"
"${package_path[@]}" env RELIEFDF_BUILD_DIR="$build_dir" "$venv/bin/python" -m pytest -q -p no:cacheprovider .
