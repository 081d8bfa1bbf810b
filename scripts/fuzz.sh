#!/usr/bin/env bash
# Open-ended fuzzing with libFuzzer, to find new inputs that break reliefdf. Not part of a test tier:
# what a coverage-guided run finds depends on the clock and the machine. (The full tier's fuzz gate
# is deterministic: the `fuzz` ctest label, fixed mutations of the committed seeds; docs/developing.md.)
# Usage: scripts/fuzz.sh [SECONDS] [BUILD_DIR]      (defaults: 600 s per target, build-fuzz)
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for SECONDS with a random seed
# (RELIEFDF_FUZZ_SEED=N fixes it), from the committed seeds (tests/fuzz/seeds/), the regression corpus
# (tests/fuzz/corpus/) and the corpus of earlier runs (BUILD_DIR/fuzz-corpus/<target>/), where new
# coverage accumulates. A finding lands in BUILD_DIR/fuzz-findings/ and fails the script: add it to
# tests/fuzz/corpus/<target>/ under a name that says what it is (its README), and fix the reader.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-600}"
build_dir="${2:-$root/build-fuzz}"
seed="${RELIEFDF_FUZZ_SEED:-0}"  # 0: libFuzzer picks one and prints it
targets=(read_vdb read_exr read_ktx2 height_map command_line)

bash "$root/scripts/install-deps.sh"
CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRELIEFDF_FUZZ=ON -DRELIEFDF_BUILD_TESTS=OFF >/dev/null
cmake --build "$build_dir" --parallel "$(nproc)" --target fuzz_targets

mkdir -p "$build_dir/fuzz-findings"
stamp="$build_dir/fuzz-findings/.run-start"
touch "$stamp"
status=0
for target in "${targets[@]}"; do
  corpus="$build_dir/fuzz-corpus/$target"
  log="$build_dir/fuzz-$target.log"
  mkdir -p "$corpus"
  echo "fuzz: $target for $seconds s" >&2
  # -malloc_limit_mb: a single allocation past 1 GiB is a finding (the inputs are kilobytes).
  # detect_leaks=0: TBB's worker threads outlive the process's last input.
  if ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build_dir/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -seed="$seed" -rss_limit_mb=2048 \
      -malloc_limit_mb=1024 -timeout=30 -print_final_stats=1 -artifact_prefix="$build_dir/fuzz-findings/$target-" \
      "$corpus" "$root/tests/fuzz/seeds/$target" "$root/tests/fuzz/corpus/$target" >"$log" 2>&1; then
    grep -E "stat::number_of_executed_units|cov: " "$log" | tail -n 2 >&2 || true
  else
    echo "fuzz: $target FOUND a failure; see $log and $build_dir/fuzz-findings/" >&2
    # The report (libFuzzer's and the sanitizers') ends the log: fuzz builds keep stderr open.
    grep -v -E "^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse|RELOAD|INITED)" "$log" | tail -n 60 >&2
    status=1
  fi
done
# Each finding of this run, in base64, last: a log that keeps only its end still carries the input
# (base64 -d > f && build-fuzz/tests/fuzz/fuzz_<target> f).
for finding in "$build_dir"/fuzz-findings/*; do
  [ -f "$finding" ] && [ "$finding" -nt "$stamp" ] || continue
  echo "fuzz: finding $(basename "$finding") ($(stat -c %s "$finding") bytes), base64:" >&2
  head -c 16384 "$finding" | base64 -w 0 >&2
  echo >&2
done
exit "$status"
