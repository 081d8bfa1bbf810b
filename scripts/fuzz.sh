#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for SECONDS (default 60).
# Usage: scripts/fuzz.sh [SECONDS] [BUILD_DIR]      (default BUILD_DIR: build-fuzz)
# Each target starts from its seed corpus (bakes of the sample maps, made by this build) and the
# regression corpus in tests/fuzz/corpus/. New coverage goes to BUILD_DIR/fuzz-corpus/<target>/, which
# later runs resume from; a finding goes to BUILD_DIR/fuzz-findings/ and fails the script.
# RELIEFDF_FUZZ_SEED (default 1) fixes libFuzzer's random seed, so that a failure in CI reproduces
# from a fresh clone; set it to 0 for a random seed when fuzzing longer to explore.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
build_dir="${2:-$root/build-fuzz}"
targets=(read_vdb read_exr height_map command_line)
seed="${RELIEFDF_FUZZ_SEED:-1}"

bash "$root/scripts/install-deps.sh"
CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRELIEFDF_FUZZ=ON -DRELIEFDF_BUILD_TESTS=OFF >/dev/null
cmake --build "$build_dir" --parallel "$(nproc)" --target fuzz_targets fuzz_seeds

mkdir -p "$build_dir/fuzz-findings"
stamp="$build_dir/fuzz-findings/.run-start"
touch "$stamp"
status=0
for target in "${targets[@]}"; do
  corpus="$build_dir/fuzz-corpus/$target"
  mkdir -p "$corpus"
  echo "fuzz: $target for ${seconds} s" >&2
  # -malloc_limit_mb: a single allocation past 1 GiB is a finding (the inputs are kilobytes).
  # detect_leaks=0: TBB's worker threads outlive the process's last input.
  if ! ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build_dir/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -seed="$seed" -rss_limit_mb=2048 -malloc_limit_mb=1024 \
      -timeout=30 -print_final_stats=1 -artifact_prefix="$build_dir/fuzz-findings/$target-" \
      "$corpus" "$build_dir/fuzz-seeds/$target" "$root/tests/fuzz/corpus/$target" \
      >"$build_dir/fuzz-$target.log" 2>&1; then
    echo "fuzz: $target FOUND a failure; see $build_dir/fuzz-$target.log and $build_dir/fuzz-findings/" >&2
    # The report (libFuzzer's and the sanitizers') ends the log: fuzz builds keep stderr open.
    grep -v -E "^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse|RELOAD)" "$build_dir/fuzz-$target.log" | tail -n 60 >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov: " "$build_dir/fuzz-$target.log" | tail -n 2 >&2 || true
  fi
done
# Each finding of this run, in base64, last: a CI log that keeps only its end still carries the input to replay
# (base64 -d > f && build-fuzz/tests/fuzz/fuzz_<target> f).
for finding in "$build_dir"/fuzz-findings/*; do
  [ -f "$finding" ] && [ "$finding" -nt "$stamp" ] || continue
  echo "fuzz: finding $(basename "$finding") ($(stat -c %s "$finding") bytes), base64:" >&2
  head -c 16384 "$finding" | base64 -w 0 >&2
  echo >&2
done
exit "$status"
