#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite: the release build and the Python package's tests
# against it, then the same tests built with
# AddressSanitizer + UndefinedBehaviorSanitizer (skip with RELIEFDF_SKIP_SANITIZERS=1), then every
# libFuzzer target for RELIEFDF_FUZZ_SECONDS (default 60) each (skip with RELIEFDF_SKIP_FUZZ=1).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

bash "$root/scripts/build.sh" "$root/build"
ctest --test-dir "$root/build" --output-on-failure --parallel "$(nproc)"
# The Python package (pip install ., pytest) against the release build's CLI: release only.
bash "$root/scripts/test_python.sh" "$root/build"

if [ "${RELIEFDF_SKIP_SANITIZERS:-0}" != 1 ]; then
  CMAKE_BUILD_TYPE=RelWithDebInfo bash "$root/scripts/build.sh" "$root/build-asan" -DRELIEFDF_SANITIZE=ON
  # TBB's worker threads outlive main(); their allocations are not leaks of ours.
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$root/build-asan" --output-on-failure --parallel "$(nproc)"
fi

if [ "${RELIEFDF_SKIP_FUZZ:-0}" != 1 ]; then
  bash "$root/scripts/fuzz.sh" "${RELIEFDF_FUZZ_SECONDS:-60}" "$root/build-fuzz"
fi
