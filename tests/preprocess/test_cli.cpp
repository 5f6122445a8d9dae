// The dermis-preprocess command line: usage errors, real runs, bad input.
#include "preprocess_test_util.h"

#include "preprocess/normalmap.h"

#include <cstdio>
#include <fstream>
#include <iterator>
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

TEST(Cli, SimulatedSynthesisRunThenSkipThenBadInput) {
    TempDir tmp;
    Image bumps(16, 16, 3);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
            bumps.setRgb(x, y, glm::normalize(Vec3(0.3f * std::sin(x * 0.8f), 0, 1)));
    const std::string map = tmp / "detail.exr";
    ASSERT_EQ(writeNormalMap(map, bumps, false), "");
    const std::string args = "synthesize --route simulate --normal '" + map +
                             "' --texel-mm 0.1 --spp 16 -o '" + (tmp / "out") + "'";
    CliRun r = run(args);
    EXPECT_EQ(r.status, 0) << r.output;
    for (const char* stem : {"normal_r", "normal_g", "normal_b"})
        EXPECT_TRUE(fs::exists(tmp / ("out/" + std::string(stem) + ".exr"))) << stem;
    std::ifstream manifest(tmp / "out/manifest.json");
    ASSERT_TRUE(manifest.good());
    const std::string text((std::istreambuf_iterator<char>(manifest)),
                           std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\"route\": \"simulate\""), std::string::npos) << text;
    EXPECT_NE(text.find("oracle_angle_deg_r"), std::string::npos) << text;
    r = run(args);
    EXPECT_EQ(r.status, 0);
    EXPECT_TRUE(mentions(r, "up to date")) << r.output;
    r = run("synthesize --route simulate --normal '" + map +
            "' --texel-mm 0.1 --charts c.exr -o '" + (tmp / "out2") + "'");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(mentions(r, "takes no chart map")) << r.output;
    r = run("synthesize --route simulate --normal /nonexistent/n.exr --texel-mm 0.1 -o '" +
            (tmp / "out3") + "'");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(mentions(r, "/nonexistent/n.exr")) << r.output;
    EXPECT_FALSE(fs::exists(tmp / "out3/normal_r.exr"));
    r = run("synthesize --route guess --normal a.exr --texel-mm 0.1 -o out");
    EXPECT_EQ(r.status, 2);
    r = run("synthesize --mesh a.gltf -o out"); // the convolution route takes no mesh
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(mentions(r, "--mesh is for --route simulate")) << r.output;
    r = run("synthesize --route simulate --mesh /nonexistent/a.gltf -o '" + (tmp / "out4") + "'");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(mentions(r, "/nonexistent/a.gltf")) << r.output;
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
