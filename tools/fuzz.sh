#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer, see
# fuzz/CMakeLists.txt) and runs each for a while, one worker each, on a copy of its seed corpus
# (fuzz/corpus/<target>, never written to).
#   tools/fuzz.sh [SECONDS] [TARGET...]   default: 60 s for each of gltf, imageset, scene, translate
# Environment: FUZZ_BUILD_DIR (default build-fuzz in the repository), FUZZ_WORK_DIR (corpus copies,
# logs and any crash-*, timeout-*, oom-* inputs; default FUZZ_BUILD_DIR/fuzz-runs), JOBS,
# FUZZ_RUNS (stop each target after that many executions; SECONDS is then the time cap):
#   FUZZ_RUNS=1000000 tools/fuzz.sh 7200     the campaign of a million executions per target
# Exits non-zero when a target crashes, hangs (10 s per input), exceeds 2 GB or a sanitizer
# reports an error. To keep what a run found: tools/fuzz.sh's log names the input; minimise it
# with `fuzz_<target> -minimize_crash=1 -runs=100000 INPUT` and commit it to
# fuzz/regressions/<target>/ (tests/fuzz_regressions replays that folder).
set -euo pipefail
source "$(dirname "$0")/common.sh"
seconds="${1:-60}"
[ $# -gt 0 ] && shift
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(gltf imageset scene translate)
case "$seconds" in '' | *[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number (got '$seconds')" >&2; exit 2 ;; esac

"$DERMIS_ROOT/tools/deps.sh"
build="${FUZZ_BUILD_DIR:-$DERMIS_ROOT/build-fuzz}"
work="${FUZZ_WORK_DIR:-$build/fuzz-runs}"
configure "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDERMIS_FUZZ=ON \
  -DDERMIS_BUILD_BENCHMARKS=OFF -DDERMIS_BUILD_PLUGIN=OFF
cmake --build "$build" -j "$JOBS" --target "${targets[@]/#/fuzz_}"

passed=0
failed=0
for t in "${targets[@]}"; do
  dir="$work/$t"
  rm -rf "$dir"
  mkdir -p "$dir/corpus"
  cp "$DERMIS_ROOT/fuzz/corpus/$t/"* "$dir/corpus/"
  # -detect_leaks=0: no leak check after each input (third-party caches make libFuzzer re-run
  # almost every input for it); LeakSanitizer still checks the whole run at exit.
  args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -detect_leaks=0
    -print_final_stats=1 -artifact_prefix="$dir/")
  [ -n "${FUZZ_RUNS:-}" ] && args+=(-runs="$FUZZ_RUNS")
  [ "$t" = gltf ] && args+=(-dict="$DERMIS_ROOT/fuzz/gltf.dict")
  rc=0
  (cd "$dir" && "$build/fuzz/fuzz_$t" "${args[@]}" corpus >"$dir/log" 2>&1) || rc=$?
  execs=$(awk '/stat::number_of_executed_units/ {print $2}' "$dir/log")
  rate=$(awk '/stat::average_exec_per_sec/ {print $2}' "$dir/log")
  if [ "$rc" -eq 0 ]; then
    passed=$((passed + 1))
    took=$(awk '/stat::number_of_executed_units/ {n=$2} /stat::average_exec_per_sec/ {r=$2} END {if (r > 0) printf "%d", n / r}' "$dir/log")
    echo "fuzz_$t: ${execs:-?} executions in ${took:-?} s (${rate:-?}/s), no finding"
  else
    failed=$((failed + 1))
    echo "fuzz_$t: FAILED (exit $rc) after ${execs:-?} executions; log $dir/log"
    grep -E "ERROR|SUMMARY|finding|runtime error|Assertion|Test unit written" "$dir/log" | head -20 || true
  fi
done
echo "fuzz: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
