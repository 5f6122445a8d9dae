// The dermis-preprocess command line: usage errors, hooks not built yet, a real run.
#include "preprocess_test_util.h"

#include <cstdio>
#include <sys/wait.h>

using namespace dermis;
using namespace dermis::test;

namespace {

struct CliRun {
    int status = -1;
    std::string output; // stdout and stderr
};

CliRun run(const std::string& args) {
    CliRun r;
    const std::string cmd = std::string("'") + DERMIS_PREPROCESS_EXE + "' " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof(buf), p)) > 0)
        r.output.append(buf, n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

bool mentions(const CliRun& r, const std::string& s) {
    return r.output.find(s) != std::string::npos;
}

} // namespace

TEST(Cli, UsageAndBadArguments) {
    CliRun r = run("");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "usage: dermis-preprocess"));
    r = run("--help");
    EXPECT_EQ(r.status, 0);
    EXPECT_TRUE(mentions(r, "photometric --input DIR"));
    r = run("frobnicate");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "unknown command 'frobnicate'"));
    r = run("photometric -o /tmp/x");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "needs --input"));
    r = run("photometric --input /tmp --clip abc -o /tmp/x");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "--clip needs a number"));
    r = run("photometric --input /tmp --view 1,2 -o /tmp/x");
    EXPECT_EQ(r.status, 2);
    r = run("fuse --measured a.exr --mesh-normals b.exr -o c.exr");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "--sigma"));
    r = run("synthesize --normal a.exr --texel-mm 0.1 -o out --bogus");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "unknown argument '--bogus'"));
    r = run("synthesize --normal a.exr -o out");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "--texel-mm"));
}

TEST(Cli, BakeUsageErrors) {
    CliRun r = run("bake --anything");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "unknown argument '--anything'"));
    r = run("bake --mesh a.gltf");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "-o OUTDIR"));
    r = run("bake --mesh a.gltf -o out --size 0");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "--size needs a whole number from 1 to 32768"));
    r = run("bake --mesh /nonexistent/a.gltf -o out");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(mentions(r, "/nonexistent/a.gltf"));
}

TEST(Cli, StagesNotBuiltYetExitWithTwo) {
    CliRun r = run("synthesize --route simulate --normal a.exr --texel-mm 0.1 -o out");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "not built yet"));
}

TEST(Cli, PhotometricRunThenSkipThenBadInput) {
    TempDir tmp;
    SceneFns fns;
    fns.normal = [](int x, int y, Vec3& n) { return sphereNormal(x, y, 24, 24, n); };
    fns.albedo = [](int, int) { return RGB(0.5f); };
    writeCapture(renderCapture(24, 24, fns), tmp / "in");
    CliRun r = run("photometric --input '" + (tmp / "in") + "' -o '" + (tmp / "out") +
                   "' --view 0,0,1 --dark-threshold 0.05 --png16");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(tmp / "out/normal_r.png"));
    EXPECT_TRUE(fs::exists(tmp / "out/manifest.json"));
    r = run("photometric --input '" + (tmp / "in") + "' -o '" + (tmp / "out") +
            "' --view 0,0,1 --dark-threshold 0.05 --png16");
    EXPECT_EQ(r.status, 0);
    EXPECT_TRUE(mentions(r, "up to date")) << r.output;
    fs::remove(tmp / "in/cross_z.exr");
    r = run("photometric --input '" + (tmp / "in") + "' -o '" + (tmp / "out2") + "'");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(mentions(r, "missing image 'cross_z'")) << r.output;
    EXPECT_FALSE(fs::exists(tmp / "out2"));
}
