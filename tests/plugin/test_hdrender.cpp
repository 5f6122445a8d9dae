// Golden-style tests through the real Hydra pipeline: dermis-hdrender renders
// small stages (tests/plugin/scenes) with the Dermis delegate, and the tests
// check properties of the AOVs it writes (EXR: the render buffers as Hydra
// holds them).
#include "plugin_test.h"

#include "core/metrics.h"

#include "pxr/usd/usd/zipFile.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

using namespace dermis;
using namespace dermis::test;
PXR_NAMESPACE_USING_DIRECTIVE
namespace fs = std::filesystem;

namespace {

// Small and quick: the properties tested do not need converged images.
const std::string kQuick = " --width 96 --height 64 --spp 8 --seed 1";

Vec3 meanRgb(const Image& img) {
    Vec3 sum(0);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            sum += img.rgb(x, y);
    return sum / float(std::max(1, img.width * img.height));
}

bool allFinite(const Image& img) {
    for (float v : img.pixels)
        if (!std::isfinite(v)) return false;
    return true;
}

int id(const Image& img, int x, int y) {
    return int(std::lround(img.at(x, y)[0]));
}

int coverage(const Image& primId) {
    int n = 0;
    for (int y = 0; y < primId.height; ++y)
        for (int x = 0; x < primId.width; ++x)
            n += id(primId, x, y) >= 0;
    return n;
}

// Renders `args`, expecting success; returns the combined output.
std::string renderOk(const std::string& args) {
    const RunResult r = hdrender(args);
    EXPECT_EQ(r.exitCode, 0) << "dermis-hdrender " << args << "\n" << r.output;
    return r.output;
}

void writeChecker(const std::string& path) {
    Image img(64, 64, 3);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            img.setRgb(x, y, Vec3(((x / 8 + y / 8) % 2) ? 0.95f : 0.05f));
    ASSERT_EQ(writeImageAtomic(path, img, 8), "");
}

// Raw tangent-space normal maps: bumps whose slope shrinks from the specular
// map to red (red light diffuses furthest in skin, so its map is smoothest).
void writeBumpMaps(const std::string& dir) {
    const std::pair<const char*, float> maps[] = {{"bump_spec.exr", 1.0f},
                                                  {"bump_r.exr", 0.15f},
                                                  {"bump_g.exr", 0.45f},
                                                  {"bump_b.exr", 0.7f}};
    for (const auto& [name, amplitude] : maps) {
        Image img(128, 128, 3);
        for (int y = 0; y < 128; ++y)
            for (int x = 0; x < 128; ++x) {
                const float u = float(x) / 128 * 2 * kPi * 8, v = float(y) / 128 * 2 * kPi * 8;
                const Vec3 n =
                    glm::normalize(Vec3(-amplitude * std::cos(u), -amplitude * std::cos(v), 1));
                img.setRgb(x, y, n);
            }
        ASSERT_EQ(writeImageAtomic(dir + "/" + name, img, 32), "");
    }
}

// Copies a scene into its own folder (tests write textures beside it).
std::string copyScene(const std::string& name, const std::string& folder) {
    const std::string dir = outPath(folder);
    fs::create_directories(dir);
    fs::copy_file(scene(name), dir + "/" + name, fs::copy_options::overwrite_existing);
    return dir;
}

// The start of a stage: /World (y up) with a camera /World/Cam of a 24 mm wide aperture at
// `translate`, looking down -z; the caller closes /World.
std::string stageWithCamera(float focalLength, float verticalAperture, const char* translate) {
    std::ostringstream o;
    o << "#usda 1.0\n(\n    defaultPrim = \"World\"\n    upAxis = \"Y\"\n)\n"
      << "def Xform \"World\"\n{\n    def Camera \"Cam\"\n    {\n"
      << "        float focalLength = " << focalLength << "\n"
      << "        float horizontalAperture = 24\n"
      << "        float verticalAperture = " << verticalAperture << "\n"
      << "        double3 xformOp:translate = " << translate << "\n"
      << "        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }";
    return o.str();
}

} // namespace

class EveryLightType : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryLightType, LightsTheSceneWithoutNaN) {
    const std::string out = outPath(GetParam() + ".exr");
    renderOk(scene("light_" + GetParam() + ".usda") + " -o " + out + kQuick);
    const Image img = readExr(out);
    ASSERT_FALSE(img.empty());
    EXPECT_TRUE(allFinite(img));
    const Vec3 m = meanRgb(img);
    EXPECT_GT(m.x + m.y + m.z, 3e-3f) << GetParam() << " light leaves the image black";
}

INSTANTIATE_TEST_SUITE_P(Plugin, EveryLightType,
                         ::testing::Values("distant", "dome", "sphere", "rect", "disk",
                                           "cylinder"));

TEST(HdRender, AovsFollowHydraConventions) {
    const std::string out = outPath("color.exr");
    const std::string log =
        renderOk(scene("light_distant.usda") + " -o " + out +
                 " --aov color,depth,normal,primId,instanceId,elementId,albedo" + kQuick);
    EXPECT_NE(log.find("time to first image"), std::string::npos) << log;
    auto aov = [&](const char* name) {
        return readExr(out.substr(0, out.size() - 4) + "." + name + ".exr");
    };
    const Image color = readExr(out), depth = aov("depth"), normal = aov("normal"),
                prim = aov("primId"), inst = aov("instanceId"), elem = aov("elementId"),
                albedo = aov("albedo");
    ASSERT_EQ(color.channels, 4); // HdFormatFloat32Vec4
    ASSERT_EQ(depth.channels, 1);
    std::set<int> prims;
    int hits = 0, misses = 0;
    for (int y = 0; y < prim.height; ++y)
        for (int x = 0; x < prim.width; ++x) {
            const int p = id(prim, x, y);
            const float d = depth.at(x, y)[0];
            EXPECT_TRUE(d >= 0 && d <= 1) << d;
            if (p < 0) {
                ++misses;
                EXPECT_EQ(d, 1.0f);
                EXPECT_EQ(id(inst, x, y), -1);
                EXPECT_EQ(id(elem, x, y), -1);
                continue;
            }
            ++hits;
            prims.insert(p);
            EXPECT_LT(d, 1.0f);
            EXPECT_NEAR(glm::length(normal.rgb(x, y)), 1.0f, 1e-3f);
            EXPECT_EQ(id(inst, x, y), 0); // nothing is instanced here
            EXPECT_GE(id(elem, x, y), 0);
        }
    EXPECT_GT(hits, 0);
    EXPECT_GT(misses, 0); // the sky above the ground
    EXPECT_EQ(prims.size(), 3u) << "ground, box and ball should have one primId each";
    // The ground is one quad: every ground pixel is element (face) 0. The
    // bottom-centre pixel sees the ground.
    const int ground = id(prim, prim.width / 2, prim.height - 1);
    ASSERT_GE(ground, 0);
    for (int y = 0; y < prim.height; ++y)
        for (int x = 0; x < prim.width; ++x) {
            if (id(prim, x, y) == ground) {
                ASSERT_EQ(id(elem, x, y), 0) << "elementId is not the authored face";
            }
        }
    // Nearer is smaller: the bottom row (close ground) is nearer than the middle.
    EXPECT_LT(depth.at(prim.width / 2, prim.height - 1)[0],
              depth.at(prim.width / 2, prim.height / 2)[0] + 1e-6f);
    EXPECT_GT(meanRgb(albedo).x, 0.05f);
}

// The render stats hosts read (progress, clock, memory) and where the first image's time went.
TEST(HdRender, RenderStatsReportProgressTimesAndMemory) {
    const std::string log = renderOk(scene("light_dome.usda") + " -o " + outPath("stats.exr") +
                                     " --print-stats" + kQuick);
    std::map<std::string, std::string> stats;
    std::istringstream lines(log);
    for (std::string line; std::getline(lines, line);) {
        const size_t at = line.find(": stat "), eq = line.find(" = ");
        if (at != std::string::npos && eq != std::string::npos)
            stats[line.substr(at + 7, eq - at - 7)] = line.substr(eq + 3);
    }
    auto real = [&](const std::string& name) {
        EXPECT_TRUE(stats.count(name)) << "no render stat " << name << "\n" << log;
        return stats.count(name) ? std::stod(stats[name]) : -1.0;
    };
    EXPECT_EQ(stats["rendererName"], "Dermis");
    EXPECT_EQ(real("percentDone"), 100.0) << "a converged render is done";
    EXPECT_EQ(real("fractionDone"), 1.0);
    EXPECT_EQ(real("numCompletedSamples"), 8.0);
    const double first = real("dermis:firstImageSeconds"), total = real("totalClockTime");
    EXPECT_GT(first, 0);
    EXPECT_GE(total, first);
    EXPECT_GT(real("dermis:syncSeconds"), 0) << "the stage's prims were synced";
    EXPECT_GT(real("dermis:worldSeconds"), 0);
    EXPECT_GT(real("dermis:firstPassSeconds"), 0);
    // The steps of the first image happen one after the other, inside it.
    EXPECT_LE(real("dermis:sceneSeconds") + real("dermis:worldSeconds") +
                  real("dermis:setupSeconds") + real("dermis:firstPassSeconds"),
              first + 1e-4);
    EXPECT_LE(real("dermis:textureSeconds"), real("dermis:worldSeconds"));
    EXPECT_GT(real("totalMemory"), 1e7);
    EXPECT_GE(real("peakMemory"), real("totalMemory"));
    EXPECT_EQ(real("dermis:firstImageBlock"), 1.0) << "a 96-pixel image has no preview";

    // A larger image shows a preview first: a path per 4x4 pixels at 512 (render/renderer.h).
    const std::string preview = renderOk(scene("light_dome.usda") + " -o " +
                                         outPath("preview.exr") + " --width 512 --spp 2 --seed 1");
    EXPECT_NE(preview.find("preview (a path per 4x4 pixels)"), std::string::npos) << preview;
}

TEST(HdRender, SameImageForOneAndTwoThreads) {
    const std::string a = outPath("t1.exr"), b = outPath("t2.exr");
    renderOk(scene("light_dome.usda") + " -o " + a + kQuick + " --threads 1");
    renderOk(scene("light_dome.usda") + " -o " + b + kQuick + " --threads 2");
    EXPECT_EQ(rmse(readExr(a), readExr(b)), 0.0);
}

TEST(HdRender, SeedChangesNoiseOnly) {
    const std::string a = outPath("s1.exr"), b = outPath("s2.exr");
    renderOk(scene("light_sphere.usda") + " -o " + a + kQuick);
    renderOk(scene("light_sphere.usda") + " -o " + b + " --width 96 --height 64 --spp 8 --seed 2");
    const double e = rmse(readExr(a), readExr(b));
    EXPECT_GT(e, 0.0);
    EXPECT_LT(e, 0.2);
}

TEST(HdRender, EditMovingAPrimChangesTheImage) {
    const std::string out = outPath("move.exr");
    const std::string log =
        renderOk(scene("light_dome.usda") + " -o " + out + " --aov color,primId --edit " +
                 scene("edit_move.usda") + kQuick);
    EXPECT_NE(log.find("attribute value"), std::string::npos)
        << "the edit was not applied as a delta:\n"
        << log;
    const std::string edited = outPath("move.edited.exr");
    ASSERT_TRUE(fs::exists(edited));
    EXPECT_GT(rmse(readExr(out), readExr(edited)), 0.01);
    EXPECT_GT(rmse(readExr(outPath("move.primId.exr")), readExr(outPath("move.edited.primId.exr"))),
              0.0);
}

TEST(HdRender, MaterialEditRestartsTheRender) {
    // Only the material changes: no mesh is dirtied, yet the image must follow.
    const std::string out = outPath("mat.exr");
    renderOk(scene("light_dome.usda") + " -o " + out + " --edit " + scene("edit_material.usda") +
             kQuick);
    const Vec3 before = meanRgb(readExr(out)), after = meanRgb(readExr(outPath("mat.edited.exr")));
    EXPECT_GT(after.y - after.x, before.y - before.x + 0.005f) << "the box did not turn green";
}

// Change tracking: how each kind of edit is absorbed (the delegate's render stats, printed by
// dermis-hdrender), and that the edited image is the one a fresh render of the edited stage
// gives: a reused or refitted BVH must trace exactly like a new one.
struct EditCase {
    const char* edit;
    const char* expected; // the edited render's mesh counts
};

void PrintTo(const EditCase& c, std::ostream* os) {
    *os << c.edit;
}

class HdRenderEdit : public ::testing::TestWithParam<EditCase> {};

TEST_P(HdRenderEdit, IsAbsorbedAsExpectedAndMatchesAFreshRender) {
    const EditCase c = GetParam();
    const std::string out = outPath("before.exr"), edited = outPath("before.edited.exr");
    const std::string log =
        renderOk(scene("light_dome.usda") + " -o " + out + " --edit " + scene(c.edit) + kQuick);
    EXPECT_NE(log.find("render: meshes 3 built, 0 refitted, 0 reused"), std::string::npos) << log;
    EXPECT_NE(log.find(std::string("edited: meshes ") + c.expected), std::string::npos)
        << "expected " << c.expected << ":\n"
        << log;
    // The same stage with the edit composed in from the start.
    const std::string composed = outPath("composed.usda");
    {
        std::ofstream f(composed);
        f << "#usda 1.0\n(\n    subLayers = [@" << scene(c.edit) << "@, @"
          << scene("light_dome.usda") << "@]\n)\n";
    }
    const std::string fresh = outPath("fresh.exr");
    renderOk(composed + " -o " + fresh + kQuick);
    const Image a = readExr(edited), b = readExr(fresh);
    EXPECT_EQ(rmse(a, b), 0.0) << "the edited render differs from a fresh render of the edit";
    EXPECT_GT(rmse(a, readExr(out)), 1e-3) << "the edit did not change the image";
}

INSTANTIATE_TEST_SUITE_P(
    ChangeTracking, HdRenderEdit,
    ::testing::Values(EditCase{"edit_move.usda", "0 built, 0 refitted, 3 reused"},
                      EditCase{"edit_material.usda", "0 built, 0 refitted, 3 reused"},
                      EditCase{"edit_points.usda", "0 built, 1 refitted, 2 reused"},
                      EditCase{"edit_topology.usda", "1 built, 0 refitted, 2 reused"},
                      // The ball is tessellated for the view: again when the camera comes near;
                      // when it moves a little, no World is built (the stats stay the first's).
                      EditCase{"edit_camera_near.usda", "1 built, 0 refitted, 2 reused"},
                      EditCase{"edit_camera_nudge.usda", "3 built, 0 refitted, 0 reused"}),
    [](const ::testing::TestParamInfo<EditCase>& info) {
        std::string n = info.param.edit;
        n = n.substr(5, n.size() - 10); // edit_NAME.usda -> NAME
        return n;
    });

// A lookdev artist swaps one of the wavelength-dependent normal maps: no mesh is rebuilt, and
// the texture versions the scene no longer reads are freed rather than kept for the session.
TEST(ChangeTracking, SwappingANormalMapFreesTheOldTextures) {
    const std::string demo = DERMIS_EXAMPLES_DIR;
    const std::string edit = outPath("edit_normal.usda");
    {
        std::ofstream f(edit);
        f << "#usda 1.0\nover \"Asset\"\n{\nover \"Looks\"\n{\nover \"Skin\"\n{\n"
          << "over \"NormalR\"\n{\nasset inputs:file = @" << demo
          << "/diffuse_normal_b.png@\n}\n}\n}\n}\n";
    }
    const std::string log =
        renderOk(demo + "/skin_patch.usda -o " + outPath("swap.exr") + " --edit " + edit + kQuick);
    auto line = [&](const std::string& label) {
        const size_t at = log.find(label + ": meshes");
        return at == std::string::npos ? std::string() : log.substr(at, log.find('\n', at) - at);
    };
    const std::string first = line("render"), edited = line("edited");
    ASSERT_FALSE(edited.empty()) << log;
    EXPECT_NE(edited.find("meshes 0 built, 0 refitted, 1 reused"), std::string::npos) << edited;
    // The old packed set and the old red map's own entry.
    EXPECT_NE(edited.find(", 2 released"), std::string::npos) << edited;
    EXPECT_NE(first.find(", 0 released"), std::string::npos) << first;
    // One set resident before and after: the same size, since the maps are alike.
    auto megabytes = [](const std::string& l) {
        const size_t at = l.find("packed textures ");
        return at == std::string::npos ? -1.0 : std::atof(l.c_str() + at + 16);
    };
    EXPECT_GT(megabytes(first), 0.0) << first;
    EXPECT_DOUBLE_EQ(megabytes(edited), megabytes(first)) << edited;
}

TEST(HdRender, CompareExitsNonZeroBeyondTolerance) {
    const std::string ref = outPath("ref.exr"), moved = outPath("ref.edited.exr");
    renderOk(scene("light_dome.usda") + " -o " + ref + " --edit " + scene("edit_move.usda") +
             kQuick);
    const std::string same = outPath("same.exr");
    RunResult r = hdrender(scene("light_dome.usda") + " -o " + same + " --compare " + ref + kQuick);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    const std::string other = outPath("other.exr");
    r = hdrender(scene("light_dome.usda") + " -o " + other + " --compare " + moved +
                 " --tolerance 0.001" + kQuick);
    EXPECT_EQ(r.exitCode, 1) << r.output;
    EXPECT_TRUE(fs::exists(outPath("other.diff.exr")));
}

TEST(HdRender, RefineLevelAndCreasesReachSubdivision) {
    std::string log;
    auto cover = [&](const std::string& name, const std::string& args) {
        const std::string out = outPath(name + ".exr");
        log = renderOk(scene("subdiv.usda") + " -o " + out + " --aov primId --print-stats" +
                       kQuick + args);
        return out;
    };
    // The render stats count the cube's 6 quads as 12 triangles, and 4^3 times as many traced
    // at level 3.
    auto stat = [&](const std::string& name) {
        const size_t at = log.find(": stat " + name + " = ");
        return at == std::string::npos ? -1 : std::atoll(log.c_str() + at + name.size() + 10);
    };
    const int flat = coverage(readExr(cover("level0", " --refine 0")));
    EXPECT_EQ(stat("dermis:inputTriangles"), 12) << log;
    EXPECT_EQ(stat("dermis:triangles"), 12);
    const std::string smooth = cover("level3", " --refine 3 --edit " + scene("edit_creases.usda"));
    EXPECT_EQ(stat("dermis:inputTriangles"), 12) << log;
    EXPECT_EQ(stat("dermis:triangles"), 12 * 64);
    const int rounded = coverage(readExr(smooth));
    const int creased = coverage(readExr(outPath("level3.edited.exr")));
    EXPECT_LT(rounded, flat * 0.97) << "refine level 3 should shrink the Catmull-Clark cube";
    EXPECT_GT(creased, rounded * 1.02) << "sharp creases should keep the cube's corners";
}

TEST(HdRender, TexturedMaterial) {
    const std::string dir = copyScene("textured.usda", "textured");
    writeChecker(dir + "/checker.png");
    const std::string out = outPath("tex.exr");
    renderOk(dir + "/textured.usda -o " + out + " --aov albedo" + kQuick);
    const Image a = readExr(out);
    int dark = 0, bright = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            const float v = a.rgb(x, y).y;
            dark += v < 0.1f;
            bright += v > 0.6f;
        }
    const int n = a.width * a.height;
    EXPECT_GT(dark, n / 8) << "the checker's dark squares are missing";
    EXPECT_GT(bright, n / 8) << "the checker's bright squares are missing";
}

// A USDZ package's textures are read through the asset resolver: the packaged stage renders as
// the same stage with its texture beside it on disk does.
TEST(HdRender, TexturesInsideAUsdzPackageAreRead) {
    const std::string dir = copyScene("textured.usda", "usdz");
    writeChecker(dir + "/checker.png");
    const std::string plain = outPath("plain.exr"), packaged = outPath("packaged.exr");
    renderOk(dir + "/textured.usda -o " + plain + " --aov albedo" + kQuick);
    {
        UsdZipFileWriter zip = UsdZipFileWriter::CreateNew(dir + "/textured.usdz");
        ASSERT_TRUE(zip);
        ASSERT_FALSE(zip.AddFile(dir + "/textured.usda", "textured.usda").empty());
        ASSERT_FALSE(zip.AddFile(dir + "/checker.png", "checker.png").empty());
        ASSERT_TRUE(zip.Save());
    }
    fs::remove(dir + "/checker.png"); // only the package holds it now
    const std::string log =
        renderOk(dir + "/textured.usdz -o " + packaged + " --aov albedo" + kQuick);
    EXPECT_EQ(log.find("not found"), std::string::npos) << log;
    EXPECT_EQ(rmse(readExr(packaged), readExr(plain)), 0.0)
        << "the packaged texture did not reach the material";
}

// A texture named by a URI that only a pipeline's resolver understands (the test resolver's
// dermistest:, which gives neither a buffer nor a timestamp) renders as the file itself does.
TEST(HdRender, TexturesThroughAUriResolverAreRead) {
    const std::string dir = copyScene("textured.usda", "uri");
    writeChecker(dir + "/checker.png");
    const std::string plain = outPath("plain.exr"), uri = outPath("uri.exr");
    renderOk(dir + "/textured.usda -o " + plain + " --aov albedo" + kQuick);
    {
        std::ifstream in(dir + "/textured.usda");
        std::stringstream text;
        text << in.rdbuf();
        std::string usda = text.str();
        const size_t at = usda.find("@./checker.png@");
        ASSERT_NE(at, std::string::npos);
        usda.replace(at, 15, "@dermistest:checker.png@");
        std::ofstream(dir + "/uri.usda") << usda;
    }
    const RunResult r = hdrender(dir + "/uri.usda -o " + uri + " --aov albedo" + kQuick,
                                 std::string("PXR_PLUGINPATH_NAME=") + DERMIS_PLUGIN_DIR + ":" +
                                     DERMIS_TEST_RESOLVER_DIR + " DERMIS_TEST_ASSET_DIR=" + dir);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(r.output.find("not found"), std::string::npos) << r.output;
    EXPECT_EQ(rmse(readExr(uri), readExr(plain)), 0.0)
        << "the resolver's texture did not reach the material";
}

namespace {

// A stage of two unit quads side by side under a dome, seen head-on (the frame spans x in
// [-1.2, 1.2]): the left one from x = -1.1, the right one from x = 0.1, each with the given
// body (primvars, a binding), then `materials`.
std::string twoQuadsStage(const std::string& name, const std::string& left,
                          const std::string& right, const std::string& materials) {
    const std::string stage = outPath(name + ".usda");
    auto quad = [](const char* prim, float x0, const std::string& body) {
        char points[160];
        std::snprintf(points, sizeof points,
                      "[(%g, -0.5, 0), (%g, -0.5, 0), (%g, 0.5, 0), (%g, 0.5, 0)]", x0, x0 + 1,
                      x0 + 1, x0);
        return std::string("    def Mesh \"") + prim +
               "\" (\n        prepend apiSchemas = [\"MaterialBindingAPI\"]\n    )\n    {\n"
               "        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, "
               "3]\n"
               "        point3f[] points = " +
               points + "\n" + body + "    }\n";
    };
    std::ofstream(stage) << stageWithCamera(30, 16, "(0, 0, 3)")
                         << "\n    def DomeLight \"Sky\"\n    {\n    }\n"
                         << quad("Left", -1.1f, left) << quad("Right", 0.1f, right) << materials
                         << "}\n";
    return stage;
}

// An AOV of a twoQuadsStage on one Hydra path, read on its middle row.
struct QuadsAov {
    Image image;
    std::string log;
    Vec3 at(float x) const {
        const int px = int((x / 1.2f * 0.5f + 0.5f) * float(image.width)); // 1.2: the half width
        return image.rgb(px, image.height / 2);
    }
};
QuadsAov renderQuadsAov(const std::string& stage, bool sceneIndex, int spp,
                        const std::string& aov = "albedo") {
    const std::string out = stage + (sceneIndex ? ".si." : ".") + aov + ".exr";
    QuadsAov r;
    r.log = renderOk(stage + " -o " + out + " --aov " + aov + " --width 96 --height 64 --spp " +
                     std::to_string(spp) + (sceneIndex ? " --scene-index" : ""));
    r.image = readExr(out);
    return r;
}

const char* const kRedBlueVertices =
    R"(        color3f[] primvars:%s = [(1, 0, 0), (0, 0, 1), (0, 0, 1), (1, 0, 0)] (
            interpolation = "vertex"
        )
)";
std::string redBlueVertices(const char* primvar) {
    char text[256];
    std::snprintf(text, sizeof text, kRedBlueVertices, primvar);
    return text;
}

} // namespace

// displayColor per vertex colours the fallback material of a mesh with no material, and not a
// bound material (UsdPreviewSurface ignores it, as Storm does).
TEST(HdRender, VertexDisplayColorTintsOnlyTheFallbackMaterial) {
    const std::string stage = twoQuadsStage("display_color", redBlueVertices("displayColor"),
                                            redBlueVertices("displayColor") +
                                                "        rel material:binding = </World/Grey>\n",
                                            R"(    def Material "Grey"
    {
        token outputs:surface.connect = </World/Grey/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0.5, 0.5, 0.5)
            token outputs:surface
        }
    }
)");
    // Columns a tenth of each quad in from its left and right edges.
    const QuadsAov a = renderQuadsAov(stage, false, 1);
    const Vec3 left = a.at(-1.0f), right = a.at(-0.2f);
    EXPECT_GT(left.x, 3 * left.z) << "the red vertices' side is not red";
    EXPECT_GT(right.z, 3 * right.x) << "the blue vertices' side is not blue";
    for (const Vec3& c : {a.at(0.2f), a.at(1.0f)}) {
        EXPECT_GT(c.x, 0.2f);
        EXPECT_NEAR(c.x, c.z, 0.01f) << "the bound material took the displayColor";
    }
}

// A UsdPrimvarReader_float3 on a bound material's diffuseColor reads the mesh's primvar of its
// varname (here per vertex), on both Hydra paths; a mesh without it gets the reader's fallback.
TEST(HdRender, PrimvarReaderOnDiffuseColorReadsTheMeshsPrimvar) {
    const std::string binding = "        rel material:binding = </World/Painted>\n";
    const std::string stage = twoQuadsStage("primvar_reader", redBlueVertices("tint") + binding,
                                            binding, R"(    def Material "Painted"
    {
        token outputs:surface.connect = </World/Painted/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor.connect = </World/Painted/Tint.outputs:result>
            token outputs:surface
        }
        def Shader "Tint"
        {
            uniform token info:id = "UsdPrimvarReader_float3"
            string inputs:varname = "tint"
            float3 inputs:fallback = (0.1, 0.6, 0.1)
            float3 outputs:result
        }
    }
)");
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const QuadsAov a = renderQuadsAov(stage, sceneIndex, 1);
        EXPECT_NE(a.log.find("mesh '/World/Right' has no usable primvar 'tint'"), std::string::npos)
            << a.log;
        const Vec3 left = a.at(-1.0f), right = a.at(-0.2f), fallback = a.at(0.6f);
        EXPECT_GT(left.x, 3 * left.z) << "the red vertices' side is not red";
        EXPECT_GT(right.z, 3 * right.x) << "the blue vertices' side is not blue";
        EXPECT_GT(fallback.y, 3 * fallback.x) << "the mesh without the primvar is not the fallback";
        EXPECT_GT(fallback.y, 3 * fallback.z);
    }
}

// A UsdPrimvarReader_float on a bound material's opacity, and a varying displayOpacity on a mesh
// without a material, are read per point on both Hydra paths: each quad is see-through where its
// left vertices' value is 0 and solid where its right vertices' is 1.
TEST(HdRender, PrimvarReadersAndDisplayOpacityVaryOverTheMesh) {
    const std::string stage =
        twoQuadsStage("primvar_opacity", R"(        float[] primvars:mask = [0, 1, 1, 0] (
            interpolation = "vertex"
        )
        rel material:binding = </World/Cutout>
)",
                      R"(        color3f[] primvars:displayColor = [(0.8, 0.8, 0.8)]
        float[] primvars:displayOpacity = [0, 1, 1, 0] (
            interpolation = "vertex"
        )
)",
                      R"(    def Material "Cutout"
    {
        token outputs:surface.connect = </World/Cutout/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0.8, 0.8, 0.8)
            float inputs:opacity.connect = </World/Cutout/Mask.outputs:result>
            token outputs:surface
        }
        def Shader "Mask"
        {
            uniform token info:id = "UsdPrimvarReader_float"
            string inputs:varname = "mask"
            float inputs:fallback = 1
            float outputs:result
        }
    }
)");
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const QuadsAov a = renderQuadsAov(stage, sceneIndex, 64);
        for (const float left : {-1.0f, 0.2f}) {
            const float seeThrough = a.at(left).y, solid = a.at(left + 0.8f).y;
            EXPECT_GT(solid, 0.5f) << "the quad at " << left << " is not solid on its right";
            EXPECT_LT(seeThrough, 0.3f * solid) << "the quad at " << left << " is not see-through";
        }
        // The primvar as an AOV: the first hit's, see-through or not; 0 on the other mesh.
        const QuadsAov mask = renderQuadsAov(stage, sceneIndex, 1, "primvars:mask");
        EXPECT_NEAR(mask.at(-1.0f).x, 0.1f, 0.03f);
        EXPECT_NEAR(mask.at(-0.2f).x, 0.9f, 0.03f);
        EXPECT_EQ(mask.at(0.6f), Vec3(0)) << "the mesh without the primvar";
    }
}

namespace {

// A face (sphere), a hair cap (cube) above it and a floor, lit by one distant light from
// `towards`, with that light's UsdLux collections authored as given ("" for none).
std::string linkingStage(const std::string& name, const char* towards,
                         const std::string& collections) {
    const std::string path = outPath(name + ".usda");
    std::ofstream(path) << stageWithCamera(35, 18, "(0, 1.2, 6)") << R"(
    def Sphere "Face"
    {
        double radius = 1
    }
    def Cube "Cap"
    {
        double size = 1.2
        double3 xformOp:translate = (0, 2.2, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def Mesh "Floor"
    {
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        point3f[] points = [(-6, -1, 6), (6, -1, 6), (6, -1, -6), (-6, -1, -6)]
    }
    def DistantLight "Light"
    {
        bool inputs:normalize = true
        float inputs:intensity = 3
        float inputs:angle = 0.5
)"
                        << "        float3 xformOp:rotateXYZ = " << towards << "\n"
                        << "        uniform token[] xformOpOrder = [\"xformOp:rotateXYZ\"]\n"
                        << collections << "    }\n}\n";
    return path;
}

// Mean colour of each prim's pixels (by primId), as dermis-hdrender renders the stage.
std::map<int, Vec3> primMeans(const std::string& stage, bool sceneIndex) {
    const std::string out = stage.substr(0, stage.size() - 5) + (sceneIndex ? ".si" : "") + ".exr";
    renderOk(stage + " -o " + out + " --aov color,primId --width 96 --height 72 --spp 16 --seed 1" +
             (sceneIndex ? " --scene-index" : ""));
    const Image color = readExr(out), prim = readExr(out.substr(0, out.size() - 4) + ".primId.exr");
    std::map<int, std::pair<Vec3, int>> sum;
    for (int y = 0; y < color.height; ++y)
        for (int x = 0; x < color.width; ++x)
            if (const int p = id(prim, x, y); p >= 0) {
                sum[p].first += color.rgb(x, y);
                ++sum[p].second;
            }
    std::map<int, Vec3> mean;
    for (const auto& [p, s] : sum)
        mean[p] = s.first / float(s.second);
    return mean;
}

} // namespace

// UsdLux light linking through both Hydra paths: a rim light whose lightLink collection holds
// the face lights nothing else, and a key light whose shadowLink collection leaves out the cap
// casts no shadow from it.
TEST(HdRender, LightAndShadowLinkingFromUsdLuxCollections) {
    const char* rim = "(-35, 75, 0)"; // from the side (+x) and above
    const char* key = "(-90, 0, 0)";  // straight down: the cap shades the face's top
    const std::string rimAll = linkingStage("rim_all", rim, "");
    const std::string rimFace =
        linkingStage("rim_face", rim,
                     "        uniform bool collection:lightLink:includeRoot = 0\n"
                     "        rel collection:lightLink:includes = </World/Face>\n");
    const std::string keyAll = linkingStage("key_all", key, "");
    const std::string keyNoCap = linkingStage(
        "key_nocap", key, "        rel collection:shadowLink:excludes = </World/Cap>\n");
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const std::map<int, Vec3> all = primMeans(rimAll, sceneIndex),
                                  face = primMeans(rimFace, sceneIndex);
        ASSERT_EQ(all.size(), 3u) << "face, cap and floor should each have a primId";
        for (const auto& [p, c] : all)
            ASSERT_GT(c.x, 0.02f) << "the unlinked rim light should light prim " << p;
        // The face is the one prim the linked rim light still lights.
        int lit = 0;
        for (const auto& [p, c] : face) {
            if (c.x > 0.5f * all.at(p).x) {
                ++lit;
                EXPECT_GT(c.x, 0.01f);
            } else {
                EXPECT_LT(c.x, 0.1f * all.at(p).x) << "prim " << p << " is lit by the rim light";
            }
        }
        EXPECT_EQ(lit, 1) << "the rim light should light the face only";
        const std::map<int, Vec3> shaded = primMeans(keyAll, sceneIndex),
                                  unshaded = primMeans(keyNoCap, sceneIndex);
        int brighter = 0;
        for (const auto& [p, c] : unshaded) {
            EXPECT_GE(c.x, 0.98f * shaded.at(p).x) << "prim " << p;
            brighter += c.x > 1.05f * shaded.at(p).x;
        }
        EXPECT_GE(brighter, 1) << "the cap still shades what is under it";
    }
}

// Light linking of instances: two native instances of one prototype (one Rprim, two
// instanceIds), and a key light whose lightLink collection holds only the first: the scene
// delegate's GetInstanceCategories, on both Hydra paths.
TEST(HdRender, LightLinkingReachesEachInstance) {
    const std::string stage = outPath("instances.usda");
    std::ofstream(stage) << stageWithCamera(30, 12, "(0, 0, 8)") << R"(
    def Xform "A" (
        instanceable = true
        references = </Proto>
    )
    {
        double3 xformOp:translate = (-1.2, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def Xform "B" (
        instanceable = true
        references = </Proto>
    )
    {
        double3 xformOp:translate = (1.2, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def DistantLight "Key" (
        prepend apiSchemas = ["CollectionAPI:lightLink"]
    )
    {
        bool inputs:normalize = true
        float inputs:intensity = 3
        uniform bool collection:lightLink:includeRoot = 0
        rel collection:lightLink:includes = </World/A>
    }
}
class Xform "Proto"
{
    def Sphere "Ball"
    {
        double radius = 1
    }
}
)";
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const std::string out = outPath(sceneIndex ? "instances.si.exr" : "instances.exr");
        renderOk(stage + " -o " + out + " --aov color,instanceId --width 96 --height 48 --spp 4" +
                 " --seed 1" + (sceneIndex ? " --scene-index" : ""));
        const Image color = readExr(out),
                    inst = readExr(out.substr(0, out.size() - 4) + ".instanceId.exr");
        std::map<int, std::pair<double, int>> sum; // red by instanceId
        for (int y = 0; y < color.height; ++y)
            for (int x = 0; x < color.width; ++x)
                if (const int i = id(inst, x, y); i >= 0) {
                    sum[i].first += color.rgb(x, y).x;
                    ++sum[i].second;
                }
        ASSERT_EQ(sum.size(), 2u) << "two instances";
        // Instance order follows the instancer's; the lit one is A, on the left.
        const double left = sum.begin()->second.first / sum.begin()->second.second,
                     right = sum.rbegin()->second.first / sum.rbegin()->second.second;
        const int leftId = id(inst, color.width / 4, color.height / 2);
        const double a = leftId == sum.begin()->first ? left : right,
                     b = leftId == sum.begin()->first ? right : left;
        EXPECT_GT(a, 0.05) << "the linked instance is not lit";
        EXPECT_LT(b, 0.1 * a) << "the instance outside the collection is lit";
    }
}

TEST(HdRender, SkinNormalMapsChangeTheImageByShadingMode) {
    const std::string dir = copyScene("skin.usda", "skin");
    writeBumpMaps(dir);
    std::map<std::string, Image> images;
    for (const char* mode :
         {"wavelength", "normal-map", "geometry", "sss-randomwalk", "sss-dipole", "hybrid"}) {
        const std::string out = outPath(std::string(mode) + ".exr");
        const std::string log = renderOk(dir + "/skin.usda -o " + out +
                                         " --setting dermis:shadingMode=" + mode + kQuick);
        EXPECT_EQ(log.find("bump_"), std::string::npos) << "a bump map was not read:\n" << log;
        images[mode] = readExr(out);
        EXPECT_TRUE(allFinite(images[mode]));
    }
    EXPECT_GT(rmse(images["wavelength"], images["geometry"]), 1e-3);
    EXPECT_GT(rmse(images["wavelength"], images["normal-map"]), 1e-4);
    // The subsurface references are reached from Hydra too (a render setting).
    EXPECT_GT(rmse(images["wavelength"], images["sss-dipole"]), 1e-3);
    EXPECT_GT(rmse(images["wavelength"], images["sss-randomwalk"]), 1e-3);
    EXPECT_GT(rmse(images["wavelength"], images["hybrid"]), 1e-4);
}

TEST(HdRender, InstancingGivesInstanceIds) {
    const std::string out = outPath("inst.exr");
    renderOk(scene("instancer.usda") + " -o " + out +
             " --aov primId,instanceId --width 160 --height 96 --spp 1");
    const Image prim = readExr(out), inst = readExr(outPath("inst.instanceId.exr"));
    std::map<int, std::set<int>> instancesOf;
    for (int y = 0; y < prim.height; ++y)
        for (int x = 0; x < prim.width; ++x)
            if (id(prim, x, y) >= 0) instancesOf[id(prim, x, y)].insert(id(inst, x, y));
    std::multiset<std::set<int>> found;
    for (const auto& [p, ids] : instancesOf)
        found.insert(ids);
    const std::multiset<std::set<int>> expected = {{0, 1, 2}, {0, 1, 2, 3}, {0, 1}};
    EXPECT_EQ(found, expected) << "boxes (3), nested balls (2 x 2), native instances (2)";
}

TEST(HdRender, BadInputWarnsNamingPrimsAndStillRenders) {
    const std::string out = outPath("bad.exr");
    const std::string log = renderOk(scene("bad_input.usda") + " -o " + out + kQuick);
    for (const char* prim : {"/World/WrongPrimvarTypes", "/World/NanPoints", "/World/Empty",
                             "/World/BadIndices", "no_such_texture.png"})
        EXPECT_NE(log.find(prim), std::string::npos) << "no warning names " << prim << ":\n" << log;
    const Image img = readExr(out);
    EXPECT_TRUE(allFinite(img));
    EXPECT_GT(meanRgb(img).x, 1e-3f);
}

TEST(HdRender, CamerasAndFreeCamera) {
    const std::string a = outPath("front.exr"), b = outPath("side.exr");
    renderOk(scene("light_dome.usda") + " -o " + a + kQuick);
    renderOk(scene("light_dome.usda") + " -o " + b + " --camera /World/CamSide" + kQuick);
    EXPECT_GT(rmse(readExr(a), readExr(b)), 0.01);
    // A stage without a camera is framed automatically.
    const std::string stage = outPath("nocam.usda");
    std::ofstream(stage) << "#usda 1.0\n(\n    subLayers = [@" << scene("light_dome.usda")
                         << "@]\n)\nover \"World\" {\n    over \"Cam\" (active = false) {}\n    "
                            "over \"CamSide\" (active = false) {}\n}\n";
    const std::string c = outPath("free.exr");
    renderOk(stage + " -o " + c + " --aov primId" + kQuick);
    EXPECT_GT(coverage(readExr(c)), 96 * 64 / 10);
}

TEST(HdRender, RenderSettingsReachTheRenderer) {
    const std::string a = outPath("deep.exr"), b = outPath("direct.exr");
    renderOk(scene("light_dome.usda") + " -o " + a + kQuick + " --setting dermis:maxDepth=8");
    renderOk(scene("light_dome.usda") + " -o " + b + kQuick + " --setting dermis:maxDepth=0");
    const Vec3 deep = meanRgb(readExr(a)), direct = meanRgb(readExr(b));
    EXPECT_GT(deep.x + deep.y + deep.z, (direct.x + direct.y + direct.z) * 1.05f)
        << "indirect light is missing at maxDepth 8, or maxDepth did not arrive";
}

TEST(HdRender, SceneIndexPathMatchesDelegatePath) {
    const std::string a = outPath("delegate.exr"), b = outPath("sceneindex.exr");
    renderOk(scene("light_dome.usda") + " -o " + a + " --aov primId" + kQuick);
    renderOk(scene("light_dome.usda") + " -o " + b + " --aov primId --scene-index" + kQuick);
    const int ca = coverage(readExr(a)), cb = coverage(readExr(b));
    EXPECT_GT(cb, 0);
    EXPECT_NEAR(double(cb), double(ca), 0.02 * ca)
        << "the scene-index path sees different geometry";
    const std::string c = outPath("sceneindex_color.exr"), d = outPath("delegate_color.exr");
    renderOk(scene("light_dome.usda") + " -o " + c + " --scene-index --edit " +
             scene("edit_material.usda") + kQuick);
    renderOk(scene("light_dome.usda") + " -o " + d + kQuick);
    EXPECT_LT(rmse(readExr(c), readExr(d)), 0.05);
    EXPECT_GT(rmse(readExr(outPath("sceneindex_color.edited.exr")), readExr(c)), 1e-3);
}

TEST(HdRender, PngGoesThroughTheDisplayTransform) {
    const std::string out = outPath("display.png");
    renderOk(scene("light_dome.usda") + " -o " + out + " --aov color,primId" + kQuick);
    Image img;
    ASSERT_TRUE(readImage(out, img).ok);
    EXPECT_GT(meanRgb(img).x, 0.02f);
    EXPECT_TRUE(fs::exists(outPath("display.primId.png")));
}

TEST(HdRender, OtherDelegatesRenderToo) {
    const std::string out = outPath("embree.exr");
    const RunResult r =
        hdrender(scene("light_dome.usda") + " -o " + out + " --renderer Embree" + kQuick);
    if (r.output.find("no renderer 'Embree'") != std::string::npos)
        GTEST_SKIP() << "hdEmbree is not installed";
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_GT(meanRgb(readExr(out)).x, 1e-3f);
}

TEST(HdRender, ExampleSkinPatchRenders) {
    const std::string out = outPath("example.exr");
    renderOk(std::string(DERMIS_EXAMPLES_DIR) + "/skin_patch.usda -o " + out + kQuick);
    EXPECT_TRUE(allFinite(readExr(out)));
}

// 1000 random edits (moves, visibility), Pause, Resume, Stop, Restart and render steps while
// the render runs: no crash, no deadlock (the harness times out), and no lost edit (the final
// image equals a fresh render of the final stage).
TEST(HdRender, StressEditsPauseResumeStop) {
    const std::string out = outPath("stress.exr");
    const RunResult r = hdrender(scene("instancer.usda") + " -o " + out +
                                 " --width 48 --height 32 --spp 4 --stress 1000 --timeout 120");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("stress: 1000 cycles"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("fresh render: same"), std::string::npos) << r.output;
}

// Frames are time codes, and tiles of each through Hydra merge (dermis merge) into the whole
// frame that one dermis-hdrender renders, every AOV bit for bit: the delegate renders a tile's
// data window with the display window's camera.
TEST(HdRender, FramesAndTilesMergeIntoTheWholeFrameBitForBit) {
    const std::string dir = outPath("farm");
    fs::create_directories(dir);
    // The dome scene with the box moving between time codes 1 and 2.
    {
        std::ofstream f(dir + "/animated.usda");
        f << "#usda 1.0\n(\n    subLayers = [@" << scene("light_dome.usda")
          << "@]\n)\n\nover \"World\"\n{\n    over \"Box\"\n    {\n"
             "        double3 xformOp:translate.timeSamples = { 1: (0, 0.5, 0), 2: (0.8, 0.5, 0) "
             "}\n"
             "        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }\n}\n";
    }
    const std::string stage = dir + "/animated.usda";
    const std::string opts = " --camera /World/Cam --width 45 --height 30 --spp 4 --seed 3 "
                             "--aov color,depth,primId,normal --frames 1-2";
    renderOk(stage + opts + " -o " + dir + "/whole.####.exr");
    for (int t = 0; t < 4; ++t)
        renderOk(stage + opts + " --tile " + std::to_string(t) + "/4 -o " + dir + "/tile.####.t" +
                 std::to_string(t) + ".exr");
    for (const char* frame : {"0001", "0002"}) {
        std::string tiles;
        for (int t = 0; t < 4; ++t)
            tiles += " " + dir + "/tile." + frame + ".t" + std::to_string(t) + ".exr";
        const std::string merged = dir + "/merged." + frame + ".exr";
        fs::remove(merged);
        for (const char* aov : {"depth", "primId", "normal"})
            fs::remove(dir + "/merged." + frame + "." + aov + ".exr");
        const std::string cmd =
            std::string("\"") + DERMIS_EXE + "\" merge" + tiles + " -o " + merged + " -q";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        for (const char* aov : {"", ".depth", ".primId", ".normal"}) {
            const Image whole = readExr(dir + "/whole." + frame + aov + ".exr");
            const Image m = readExr(dir + "/merged." + frame + aov + ".exr");
            ASSERT_EQ(whole.pixels.size(), m.pixels.size()) << frame << aov;
            EXPECT_EQ(std::memcmp(whole.pixels.data(), m.pixels.data(),
                                  whole.pixels.size() * sizeof(float)),
                      0)
                << "frame " << frame << aov << ": merged tiles differ from the whole frame";
        }
    }
    // The time codes reached the stage: the box moved.
    EXPECT_GT(rmse(readExr(dir + "/whole.0001.exr"), readExr(dir + "/whole.0002.exr")), 1e-3);
    // Tiles need the camera prim: the free camera is re-framed per tile.
    const RunResult r =
        hdrender(scene("light_dome.usda") + " --camera none --tile 0/2 --width 8 --height 8 -o " +
                 dir + "/free.exr");
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.output.find("camera prim"), std::string::npos) << r.output;
}
