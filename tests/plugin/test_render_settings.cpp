// UsdRender through dermis-hdrender --settings: a render settings prim's products, each with its
// camera, resolution, data window and vars, written to the products' files; its dermis:
// attributes as render settings.
#include "plugin_test.h"

#include "core/metrics.h"

#include "pxr/imaging/hd/pluginRenderDelegateUniqueHandle.h"
#include "pxr/imaging/hd/rendererPluginRegistry.h"
#include "pxr/imaging/hd/tokens.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <fstream>

using namespace dermis;
using namespace dermis::test;
namespace fs = std::filesystem;

namespace {

// light_dome.usda with a /Render scope: a beauty product through /World/Cam at 96 x 64, and a
// passes product through /World/CamSide at 64 x 48 whose data window is its lower right quarter
// (in NDC, y up), with colour, normal, primId, st (a primvar) and an LPE Dermis does not have.
std::string writeStage(const std::string& dir) {
    const std::string path = dir + "/render_settings.usda";
    std::ofstream o(path);
    o << "#usda 1.0\n(\n    subLayers = [@" << scene("light_dome.usda") << "@]\n)\n\n"
      << "def Scope \"Render\"\n{\n"
      << "    def RenderSettings \"Settings\"\n    {\n"
      << "        rel camera = </World/Cam>\n        int2 resolution = (96, 64)\n"
      << "        rel products = [</Render/Beauty>, </Render/Passes>]\n"
      << "        int dermis:spp = 4\n        int dermis:seed = 1\n    }\n"
      << "    def RenderProduct \"Beauty\"\n    {\n"
      << "        token productName = \"" << dir << "/beauty.exr\"\n"
      << "        rel orderedVars = </Render/Vars/color>\n    }\n"
      << "    def RenderProduct \"Passes\"\n    {\n"
      << "        token productName = \"" << dir << "/passes.exr\"\n"
      << "        rel camera = </World/CamSide>\n        int2 resolution = (64, 48)\n"
      << "        float4 dataWindowNDC = (0.5, 0, 1, 0.5)\n"
      << "        rel orderedVars = [</Render/Vars/color>, </Render/Vars/normal>, "
      << "</Render/Vars/primId>, </Render/Vars/st>, </Render/Vars/lpe>]\n    }\n"
      << "    def Scope \"Vars\"\n    {\n"
      << "        def RenderVar \"color\"\n        {\n            string sourceName = \"color\"\n"
      << "        }\n"
      << "        def RenderVar \"normal\"\n        {\n            uniform token dataType = "
      << "\"normal3f\"\n            string sourceName = \"normal\"\n        }\n"
      << "        def RenderVar \"primId\"\n        {\n            uniform token dataType = "
      << "\"int\"\n            string sourceName = \"primId\"\n        }\n"
      << "        def RenderVar \"st\"\n        {\n            uniform token dataType = "
      << "\"float2\"\n            string sourceName = \"st\"\n"
      << "            uniform token sourceType = \"primvar\"\n        }\n"
      << "        def RenderVar \"lpe\"\n        {\n            string sourceName = \"C<RD>L\"\n"
      << "            uniform token sourceType = \"lpe\"\n        }\n"
      << "    }\n}\n";
    return path;
}

} // namespace

TEST(RenderSettings, ProductsAreRenderedWithTheirCamerasWindowsAndVars) {
    const std::string dir = outPath("products");
    fs::create_directories(dir);
    const std::string stage = writeStage(dir);
    const RunResult r = hdrender(stage + " --settings /Render/Settings");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("render var '/Render/Vars/lpe': renderer 'Dermis' has no AOV"),
              std::string::npos)
        << r.output;

    // The beauty: the settings' camera, resolution and dermis: settings, as the command line
    // would give them.
    const std::string plain = dir + "/plain.exr";
    ASSERT_EQ(hdrender(stage + " -o " + plain +
                       " --camera /World/Cam --width 96 --height 64 --spp 4 --seed 1")
                  .exitCode,
              0);
    const Image beauty = readExr(dir + "/beauty.exr"), reference = readExr(plain);
    ASSERT_EQ(beauty.width, 96);
    ASSERT_EQ(beauty.height, 64);
    EXPECT_EQ(rmse(beauty, reference), 0.0) << "the product is not the same render";

    // The passes: a layer per var, only the data window's pixels, which are the whole
    // frame's.
    auto in = OIIO::ImageInput::open(dir + "/passes.exr");
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.full_width, 64);
    EXPECT_EQ(spec.full_height, 48);
    EXPECT_EQ(spec.x, 32);
    EXPECT_EQ(spec.y, 24);
    ASSERT_EQ(spec.width, 32);
    ASSERT_EQ(spec.height, 24);
    // EXR keeps channels in its own order: look them up by name.
    const std::vector<std::string> expected{"R",        "G",        "B",      "A",    "normal.R",
                                            "normal.G", "normal.B", "primId", "st.R", "st.G"};
    std::vector<std::string> names = spec.channelnames;
    std::sort(names.begin(), names.end());
    std::vector<std::string> sortedExpected = expected;
    std::sort(sortedExpected.begin(), sortedExpected.end());
    ASSERT_EQ(names, sortedExpected);
    auto channel = [&](const std::string& name) {
        return int(std::find(spec.channelnames.begin(), spec.channelnames.end(), name) -
                   spec.channelnames.begin());
    };
    const int n = spec.nchannels;
    std::vector<float> pixels(size_t(spec.width) * spec.height * size_t(n));
    ASSERT_TRUE(in->read_image(0, 0, 0, n, OIIO::TypeDesc::FLOAT, pixels.data()));
    const std::string side = dir + "/side.exr";
    ASSERT_EQ(hdrender(stage + " -o " + side +
                       " --camera /World/CamSide --width 64 --height 48 --spp 4 --seed 1"
                       " --aov color,primvars:st")
                  .exitCode,
              0);
    const Image whole = readExr(side), wholeSt = readExr(dir + "/side.primvars:st.exr");
    float stMax = 0;
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            const float* px = &pixels[(size_t(y) * spec.width + x) * size_t(n)];
            for (int c = 0; c < 3; ++c)
                ASSERT_EQ(px[channel(std::string(1, "RGB"[c]))], whole.at(x + 32, y + 24)[c])
                    << "pixel " << x << "," << y;
            for (int c = 0; c < 2; ++c)
                ASSERT_EQ(px[channel(std::string("st.") + "RG"[c])], wholeSt.at(x + 32, y + 24)[c])
                    << "st at " << x << "," << y;
        }
    for (int i = 0; i < wholeSt.width * wholeSt.height; ++i)
        stMax = std::max(stMax, wholeSt.pixels[size_t(i) * wholeSt.channels]);
    EXPECT_GT(stMax, 0.05f) << "the implicit sphere's st is missing from the primvars:st AOV";
}

// A batch host that drives the render through the settings prim alone (it makes the prim active
// and binds no AOVs): the delegate renders each product itself and writes its file, the same
// file, to the bit, as dermis-hdrender makes binding the products' vars as a host.
TEST(RenderSettings, TheDelegateWritesTheActivePrimsProductsWhenNoAovIsBound) {
    const std::string byHost = outPath("by_host"), byDelegate = outPath("by_delegate");
    fs::remove_all(byDelegate);
    for (const std::string& d : {byHost, byDelegate})
        fs::create_directories(d);
    const RunResult host =
        hdrender(writeStage(byHost) + " --settings /Render/Settings --scene-index");
    ASSERT_EQ(host.exitCode, 0) << host.output;
    const RunResult r =
        hdrender(writeStage(byDelegate) + " --settings /Render/Settings --products-by-delegate");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("products by the delegate: 2 written"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("render var '/Render/Vars/lpe' names no AOV of Dermis"),
              std::string::npos)
        << r.output;
    for (const char* product : {"/beauty.exr", "/passes.exr"}) {
        auto a = OIIO::ImageInput::open(byHost + product),
             b = OIIO::ImageInput::open(byDelegate + product);
        ASSERT_TRUE(a && b) << product;
        const OIIO::ImageSpec &sa = a->spec(), &sb = b->spec();
        EXPECT_EQ(sb.channelnames, sa.channelnames) << product;
        EXPECT_EQ(
            std::vector<int>({sb.x, sb.y, sb.width, sb.height, sb.full_width, sb.full_height}),
            std::vector<int>({sa.x, sa.y, sa.width, sa.height, sa.full_width, sa.full_height}))
            << product << ": not the product's data window in its image";
        std::vector<float> pa(size_t(sa.image_pixels()) * sa.nchannels),
            pb(size_t(sb.image_pixels()) * sb.nchannels);
        ASSERT_TRUE(a->read_image(0, 0, 0, sa.nchannels, OIIO::TypeDesc::FLOAT, pa.data()));
        ASSERT_TRUE(b->read_image(0, 0, 0, sb.nchannels, OIIO::TypeDesc::FLOAT, pb.data()));
        EXPECT_TRUE(pa == pb) << product << ": not the same render";
    }

    // A product the delegate cannot render is skipped, named; with nothing written the run fails.
    const std::string bad = byDelegate + "/bad.usda";
    std::ofstream(bad) << "#usda 1.0\n(\n    subLayers = [@" << scene("light_dome.usda")
                       << "@]\n)\n\ndef Scope \"Render\"\n{\n"
                       << "    def RenderSettings \"Settings\"\n    {\n"
                       << "        rel camera = </World/Cam>\n        int2 resolution = (0, 0)\n"
                       << "        rel products = </Render/Lost>\n    }\n"
                       << "    def RenderProduct \"Lost\"\n    {\n        token productName = \""
                       << byDelegate << "/lost.exr\"\n        rel orderedVars = </Render/Color>\n"
                       << "    }\n    def RenderVar \"Color\"\n    {\n"
                       << "        string sourceName = \"color\"\n    }\n}\n";
    const RunResult lost = hdrender(bad + " --settings /Render/Settings --products-by-delegate");
    EXPECT_EQ(lost.exitCode, 2) << lost.output;
    EXPECT_NE(lost.output.find("render product '/Render/Lost': resolution 0x0 is not within "
                               "1..16384; skipped"),
              std::string::npos)
        << lost.output;
    EXPECT_FALSE(fs::exists(byDelegate + "/lost.exr"));
}

TEST(RenderSettings, AMissingSettingsPrimIsReported) {
    const RunResult r = hdrender(scene("light_dome.usda") + " --settings /Render/Nope");
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find("no UsdRenderSettings prim at '/Render/Nope'"), std::string::npos)
        << r.output;
    const RunResult noOut = hdrender(scene("light_dome.usda"));
    EXPECT_EQ(noOut.exitCode, 2);
    EXPECT_NE(noOut.output.find("-o OUT is required"), std::string::npos) << noOut.output;
}

// The active render settings prim (the stage's renderSettingsPrimPath, on the scene-index path
// as usdview sets it) gives Dermis its dermis: settings through the renderSettings Bprim.
TEST(RenderSettings, TheActiveSettingsPrimsDermisAttributesAreRenderSettings) {
    const std::string dir = outPath("active");
    fs::create_directories(dir);
    const std::string stage = dir + "/active.usda";
    std::ofstream(stage) << "#usda 1.0\n(\n    renderSettingsPrimPath = \"/Render/Settings\"\n"
                         << "    subLayers = [@" << scene("light_dome.usda") << "@]\n)\n\n"
                         << "def Scope \"Render\"\n{\n    def RenderSettings \"Settings\"\n    {\n"
                         << "        int dermis:spp = 3\n    }\n}\n";
    auto completed = [&](bool sceneIndex) {
        const RunResult r = hdrender(stage + " -o " + dir + "/out.exr --width 32 --print-stats" +
                                     (sceneIndex ? " --scene-index" : ""));
        EXPECT_EQ(r.exitCode, 0) << r.output;
        const size_t at = r.output.find("stat numCompletedSamples = ");
        return at == std::string::npos ? -1 : std::atoi(r.output.c_str() + at + 27);
    };
    EXPECT_EQ(completed(true), 3) << "the settings prim's dermis:spp did not arrive";
    // UsdImaging's scene delegate makes no render settings prim active: the default stands.
    EXPECT_EQ(completed(false), 64);
}

// Settings given to CreateRenderDelegate, as husk hands them over, are the delegate's from its
// first frame: no SetRenderSetting needed. dermis:spp and convergedSamplesPerPixel are one.
TEST(RenderSettings, SettingsGivenAtCreationAreTheDelegates) {
    usePluginsFromBuildTree();
    PXR_NS::HdRenderSettingsMap settings;
    settings[PXR_NS::TfToken("dermis:spp")] = PXR_NS::VtValue(5);
    settings[PXR_NS::TfToken("dermis:maxDepth")] = PXR_NS::VtValue(2);
    PXR_NS::HdPluginRenderDelegateUniqueHandle delegate =
        PXR_NS::HdRendererPluginRegistry::GetInstance().CreateRenderDelegate(
            PXR_NS::TfToken("HdDermisRendererPlugin"), settings);
    ASSERT_TRUE(delegate) << "the Dermis plugin was not found";
    EXPECT_EQ(delegate->GetRenderSetting<int>(
                  PXR_NS::HdRenderSettingsTokens->convergedSamplesPerPixel, 0),
              5);
    EXPECT_EQ(delegate->GetRenderSetting<int>(PXR_NS::TfToken("dermis:maxDepth"), 0), 2);
    EXPECT_EQ(delegate->GetRenderSetting<int>(PXR_NS::TfToken("dermis:seed"), -1), 0)
        << "an unset setting has its default";
}
