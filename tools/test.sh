#!/usr/bin/env bash
# Quick start, step 2: build everything and run every test (ctest).
#   tools/test.sh              the Release build
#   tools/test.sh --sanitize   the same suite under AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail
source "$(dirname "$0")/common.sh"
"$DERMIS_ROOT/tools/deps.sh"
dir="$DERMIS_ROOT/build"
args=()
if [ "${1:-}" = "--sanitize" ]; then
  dir="$DERMIS_ROOT/build-sanitize"
  args=(-DDERMIS_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDERMIS_BUILD_BENCHMARKS=OFF)
  export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
  export LSAN_OPTIONS="suppressions=$DERMIS_ROOT/tools/lsan.supp"
fi
configure "$dir" "${args[@]}"
cmake --build "$dir" -j "$JOBS"
cd "$dir"
ctest -j "$JOBS" --output-on-failure --timeout 600
