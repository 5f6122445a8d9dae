// Every input in fuzz/regressions/<target>/ (the minimised inputs of past findings) and in
// fuzz/corpus/<target>/ (the seeds) must run cleanly through its fuzz target's body: a finding
// aborts the process, and under the sanitizer build any memory or UB error fails it too.
#include "fuzz/fuzz_common.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const std::string& target) {
    std::vector<fs::path> files;
    for (const char* kind : {"regressions", "corpus"}) {
        const fs::path dir = fs::path(DERMIS_FUZZ_DIR) / kind / target;
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) continue;
        for (const auto& e : fs::directory_iterator(dir, ec))
            if (e.is_regular_file(ec) && e.path().filename().string()[0] != '.')
                files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    return files;
}

void replay(const std::string& target, int (*entry)(const uint8_t*, size_t)) {
    const std::vector<fs::path> files = inputs(target);
    ASSERT_FALSE(files.empty()) << "no inputs for " << target << " under " << DERMIS_FUZZ_DIR;
    for (const fs::path& f : files) {
        // Printed first: a finding aborts the process, and this names the input that did it.
        std::fprintf(stderr, "replaying %s\n", f.string().c_str());
        std::ifstream in(f, std::ios::binary);
        const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
        ASSERT_TRUE(in.good() || in.eof()) << f;
        EXPECT_EQ(entry(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), 0) << f;
    }
}

} // namespace

// Under the sanitizers: full allocation stacks, so that tools/lsan.supp recognises the known
// leaks of third-party libraries built without frame pointers (OIIO's PNG reader leaks an error
// string when libpng long-jumps out of a truncated file). ASAN_OPTIONS still overrides it.
extern "C" const char* __asan_default_options() {
    return "fast_unwind_on_malloc=0";
}
// tools/lsan.supp, for runs without LSAN_OPTIONS (tools/test.sh --sanitize sets it too).
extern "C" const char* __lsan_default_suppressions() {
    return "leak:libtbb\nleak:libOpenImageIO\nleak:libOpenColorIO\nleak:libembree3\n";
}

TEST(FuzzRegressions, Gltf) {
    replay("gltf", dermisFuzzOneGltf);
}
TEST(FuzzRegressions, Imageset) {
    replay("imageset", dermisFuzzOneImageset);
}
TEST(FuzzRegressions, Scene) {
    replay("scene", dermisFuzzOneScene);
}
TEST(FuzzRegressions, Translate) {
    replay("translate", dermisFuzzOneTranslate);
}
