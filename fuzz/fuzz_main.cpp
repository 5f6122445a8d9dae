// libFuzzer's entry point for one target; DERMIS_FUZZ_ENTRY names its body (see CMakeLists.txt).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return DERMIS_FUZZ_ENTRY(data, size);
}

// Sanitizer defaults built into the fuzzers, so that a crash file replays the same way by hand
// (ASAN_OPTIONS and LSAN_OPTIONS still override them).
extern "C" const char* __asan_default_options() {
    // detect_leaks=0: leaks are not looked for while fuzzing. Third-party libraries built
    // without frame pointers (libstdc++, OIIO) truncate the fast-unwound allocation stacks, so
    // tools/lsan.supp cannot match their known leaks; tests/fuzz_regressions replays the
    // committed inputs with full stacks and leak checking instead. Growth is still caught by
    // -rss_limit_mb.
    return "detect_leaks=0";
}

extern "C" const char* __ubsan_default_options() {
    return "print_stacktrace=1";
}

// Allocations that third-party libraries keep for the life of the process (tools/lsan.supp).
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libtbb\nleak:libOpenImageIO\nleak:libOpenColorIO\nleak:libembree3\n";
}
