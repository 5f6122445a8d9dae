// Shared by the plugin tests: the environment that makes USD find the
// build tree's plugins, and running dermis-hdrender.
#pragma once

#include "core/image.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace dermis::test {

// Every test calls this first: USD's Plug registry reads the variable once,
// at its first use, and the hdrender child processes inherit it.
inline void usePluginsFromBuildTree() {
    setenv("PXR_PLUGINPATH_NAME", DERMIS_PLUGIN_DIR, 1);
}

inline std::string outDir() {
    usePluginsFromBuildTree();
    const std::string d = DERMIS_TEST_OUT;
    std::filesystem::create_directories(d);
    return d;
}

// A path in the output folder, unique to the running test.
inline std::string outPath(const std::string& name) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string test = std::string(info->test_suite_name()) + "." + info->name();
    for (char& c : test)
        if (c == '/') c = '_';
    return outDir() + "/" + test + "." + name;
}

inline std::string scene(const std::string& name) {
    return std::string(DERMIS_SCENES_DIR) + "/" + name;
}

struct RunResult {
    int exitCode = -1;
    std::string output; // stdout and stderr
};

// `environment`: NAME=VALUE words the run gets on top of the test's own environment.
inline RunResult hdrender(const std::string& args, const std::string& environment = "") {
    static int counter = 0;
    const std::string log = outPath("run" + std::to_string(counter++) + ".log");
    const std::string cmd = (environment.empty() ? "" : "env " + environment + " ") + "\"" +
                            DERMIS_HDRENDER + "\" " + args + " > \"" + log + "\" 2>&1";
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    r.output = ss.str();
    return r;
}

inline Image readExr(const std::string& path) {
    Image img;
    const ImageReadResult r = readImage(path, img);
    EXPECT_TRUE(r.ok) << r.error;
    return img;
}

} // namespace dermis::test
