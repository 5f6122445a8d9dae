// Golden images of the test stages through the whole Hydra pipeline, compared with committed
// references (tests/plugin/golden) within a tolerance: dermis-hdrender for every stage (colour,
// and the primId AOV where instancing is tested), and usdrecord --disableGpu --renderer Dermis
// where OpenUSD's Python tools are installed. DERMIS_UPDATE_GOLDENS=1 rewrites the references.
#include "plugin_test.h"

#include "core/metrics.h"

#include <cstdlib>

using namespace dermis;
using namespace dermis::test;
namespace fs = std::filesystem;

namespace {

const double kTolerance = 0.01; // RMSE; the images are deterministic, this absorbs libm drift

bool updating() {
    return std::getenv("DERMIS_UPDATE_GOLDENS") != nullptr;
}

void compareWithGolden(const std::string& rendered, const std::string& goldenName) {
    const std::string golden = std::string(DERMIS_PLUGIN_GOLDEN_DIR) + "/" + goldenName;
    if (updating()) {
        fs::copy_file(rendered, golden, fs::copy_options::overwrite_existing);
        std::printf("updated %s\n", golden.c_str());
        return;
    }
    ASSERT_TRUE(fs::exists(golden)) << golden << " is missing (DERMIS_UPDATE_GOLDENS=1 makes it)";
    const Image a = readExr(rendered), b = readExr(golden);
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    Image diff;
    const double e = rmse(a, b, &diff);
    if (e > kTolerance) writeImageAtomic(rendered + ".diff.exr", diff);
    EXPECT_LE(e, kTolerance) << rendered << " differs from " << golden << " (difference image "
                             << rendered << ".diff.exr)";
}

struct GoldenCase {
    const char* stage;
    const char* aov;
};

class HdRenderGolden : public ::testing::TestWithParam<GoldenCase> {};

} // namespace

TEST_P(HdRenderGolden, MatchesTheReference) {
    const GoldenCase& g = GetParam();
    const std::string name = std::string(g.stage) + "." + g.aov + ".exr";
    const std::string out = outPath(name);
    const RunResult r = hdrender(scene(std::string(g.stage) + ".usda") + " -o " + out + " --aov " +
                                 g.aov + " --width 64 --height 48 --spp 16 --seed 3");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    compareWithGolden(out, name);
}

INSTANTIATE_TEST_SUITE_P(
    Stages, HdRenderGolden,
    ::testing::Values(GoldenCase{"light_dome", "color"}, GoldenCase{"light_rect", "color"},
                      GoldenCase{"light_distant", "color"}, GoldenCase{"subdiv", "color"},
                      GoldenCase{"instancer", "color"}, GoldenCase{"instancer", "primId"},
                      GoldenCase{"light_dome", "normal"}),
    [](const ::testing::TestParamInfo<GoldenCase>& i) {
        return std::string(i.param.stage) + "_" + i.param.aov;
    });

TEST(UsdRecordGolden, DermisThroughUsdRecordMatchesTheReference) {
#ifdef DERMIS_SANITIZED
    GTEST_SKIP() << "usdrecord (Python, not instrumented) cannot load an ASan-built hdDermis";
#endif
    const std::string usdrecord = DERMIS_USDRECORD;
    if (usdrecord.empty() || !fs::exists(usdrecord))
        GTEST_SKIP() << "usdrecord is not installed with this OpenUSD";
    for (const char* stage : {"light_dome", "instancer"}) {
        const std::string out = outPath(std::string(stage) + ".exr");
        const std::string cmd = "PYTHONPATH=\"" DERMIS_USD_PYTHONPATH "\" \"" + usdrecord +
                                "\" --disableGpu --renderer Dermis --camera /World/Cam "
                                "--imageWidth 64 \"" +
                                scene(std::string(stage) + ".usda") + "\" \"" + out + "\" > \"" +
                                out + ".log\" 2>&1";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << "usdrecord failed; see " << out << ".log";
        compareWithGolden(out, std::string("usdrecord_") + stage + ".exr");
    }
}
