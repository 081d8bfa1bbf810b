#!/usr/bin/env bash
# Sets up, builds and tests reliefdf. Usage: bash scripts/test.sh [--full]
#   (no flag)  the fast tier, a newcomer's check: the release build in build/ (with the Python
#              extension module), the tests labelled unit and cli, and the Python package's tests.
#   --full     everything CI runs (.ci/run): the fast tier, then the release build's gpu (GLSL under
#              Mesa llvmpipe), slow (the brute-force references), consumer (the installed and
#              add_subdirectory projects) and fuzz (fixed mutations of the seeds, the bit-flip sweep)
#              tests, the Python tests again against `pip install .`, then the unit, cli, gpu and
#              fuzz tests again in build-asan/, with ASan + UBSan.
# Every test carries one of those labels (the full tier fails on one that does not), a label that
# selects no test fails, and a test whose tool is missing fails instead of skipping.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in
  "") full=0 ;;
  --full) full=1 ;;
  *) echo "usage: bash scripts/test.sh [--full]" >&2; exit 2 ;;
esac
export RELIEFDF_REQUIRE_TOOLS=1
jobs="$(nproc)"
# Each stage says how long it took, so that a slow tier shows where its time goes.
stage_start=$SECONDS
stage_done() {  # NAME
  echo "test.sh: $1 took $((SECONDS - stage_start)) s" >&2
  stage_start=$SECONDS
}
# A test's label must select at least one test: a renamed label fails instead of running nothing.
run_label() {  # BUILD_DIR LABEL_REGEX
  ctest --test-dir "$1" --output-on-failure --parallel "$jobs" --no-tests=error -L "$2"
}

# The Python package's venv first: the release build makes its extension module with the venv's nanobind.
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/python_venv.sh" "$root/build/python-venv"
# The benchmarks are no test's: the fast tier leaves them out, and --full builds them.
python_module=(-DRELIEFDF_PYTHON_MODULE=ON -DPython_EXECUTABLE="$root/build/python-venv/bin/python")
stage_done "setting up (packages, venv)"
bash "$root/scripts/build.sh" "$root/build" "${python_module[@]}" -DRELIEFDF_BUILD_BENCHMARKS="$([ "$full" = 1 ] && echo ON || echo OFF)"
stage_done "the release build"
run_label "$root/build" '^(unit|cli)$'
stage_done "the unit and cli tests"
bash "$root/scripts/test_python.sh" "$root/build"
stage_done "the Python tests"
echo "test.sh: the fast tier passed in $SECONDS s" >&2
[ "$full" = 1 ] || exit 0

unlabelled="$(ctest --test-dir "$root/build" -N -LE '^(unit|cli|gpu|slow|consumer|fuzz)$' | sed -n 's/^Total Tests: //p')"
if [ "$unlabelled" != 0 ]; then
  echo "test.sh: $unlabelled tests carry no tier label:" >&2
  ctest --test-dir "$root/build" -N -LE '^(unit|cli|gpu|slow|consumer|fuzz)$' >&2
  exit 1
fi
run_label "$root/build" '^(gpu|slow|consumer|fuzz)$'
stage_done "the gpu, slow, consumer and fuzz tests"
# The package as users install it: `pip install .` builds its own static libraries.
bash "$root/scripts/test_python.sh" "$root/build" --wheel
stage_done "the wheel and its Python tests"

# -O1 -g1, as the sanitizers' documentation advises: line tables are all a report needs, and the
# build takes about half the compiler time of -O2 -g.
CMAKE_BUILD_TYPE=RelWithDebInfo bash "$root/scripts/build.sh" "$root/build-asan" -DRELIEFDF_SANITIZE=ON -DRELIEFDF_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG"
stage_done "the sanitizer build"
# TBB's worker threads outlive main(); their allocations are not leaks of ours.
# The slow brute-force references are left out there: they run the code the unit tests run under the
# sanitizers, on larger maps, and check numbers the sanitizers do not change.
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  run_label "$root/build-asan" '^(unit|cli|gpu|fuzz)$'
stage_done "the sanitizer tests"
echo "test.sh: the full tier passed in $SECONDS s" >&2
