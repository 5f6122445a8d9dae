// GeomSubsets through the whole Hydra pipeline: the shipped head as one mesh whose faces carry
// a skin material, and lips and eyes subsets with materials of their own, as DCCs export a
// face. At one sample per pixel the albedo AOV is the first hit's, the same ray as elementId's,
// so every pixel's albedo must be the material of the subset its authored face is in.
#include "plugin_test.h"

#include "render/gltf_loader.h"

#include <map>
#include <sstream>

using namespace dermis;
using namespace dermis::test;
namespace fs = std::filesystem;

namespace {

const std::string kHead =
    std::string(DERMIS_SOURCE_DIR) + "/data/lee-perry-smith/LeePerrySmith.glb";

const Vec3 kSkin(0.63f, 0.42f, 0.34f), kLips(0.7f, 0.1f, 0.12f), kEyes(0.1f, 0.2f, 0.8f);

struct HeadStage {
    std::string path;
    std::vector<int> subsetOfFace; // 0: skin (no subset or the unbound one), 1: lips, 2: eyes
};

template <class T> std::string list(const std::vector<T>& v, std::string (*item)(const T&)) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i)
        s += (i ? ", " : "") + item(v[i]);
    return s + "]";
}
std::string num(const int& i) {
    return std::to_string(i);
}
std::string point(const Vec3& p) {
    std::ostringstream o;
    o.precision(9);
    o << "(" << p.x << ", " << p.y << ", " << p.z << ")";
    return o.str();
}

// The head's mesh (face towards +z, y up) with subsets picked by where a face's centre is:
// the mouth's band and the two eyes' (in the head's own units, about 8 high). A third subset
// has no binding and one names a face that does not exist.
HeadStage writeHeadStage(const std::string& dir) {
    SceneDesc scene;
    EXPECT_EQ(loadGltf(kHead, GltfLoadOptions(), &scene), "");
    const MeshDesc& m = scene.meshes.at(0);
    HeadStage out;
    std::vector<int> lips, eyes, unbound;
    size_t corner = 0;
    for (size_t f = 0; f < m.faceVertexCounts.size(); ++f) {
        Vec3 c(0);
        for (int k = 0; k < m.faceVertexCounts[f]; ++k)
            c += m.positions[size_t(m.faceVertexIndices[corner + size_t(k)])];
        c /= float(m.faceVertexCounts[f]);
        corner += size_t(m.faceVertexCounts[f]);
        const bool front = c.z > 1.2f;
        int subset = 0;
        if (front && std::abs(c.x) < 0.6f && c.y > -0.35f && c.y < 0.05f) {
            lips.push_back(int(f));
            subset = 1;
        } else if (front && std::abs(c.x) > 0.35f && std::abs(c.x) < 1.4f && c.y > 0.55f &&
                   c.y < 1.0f) {
            eyes.push_back(int(f));
            subset = 2;
        } else if (front && c.y > -0.8f && c.y < -0.45f) {
            unbound.push_back(int(f)); // the chin: a subset with no material of its own
        }
        out.subsetOfFace.push_back(subset);
    }
    EXPECT_GT(lips.size(), 20u);
    EXPECT_GT(eyes.size(), 20u);
    EXPECT_GT(unbound.size(), 20u);
    std::vector<int> stray = {int(m.faceVertexCounts.size()) + 5};

    auto material = [](const char* name, const Vec3& c, bool skin) {
        return std::string("        def Material \"") + name +
               "\"\n        {\n            token outputs:surface.connect = </World/Looks/" + name +
               "/Surface.outputs:surface>\n            def Shader \"Surface\"" +
               (skin ? " (\n                prepend apiSchemas = [\"DermisSkinAPI\"]\n            )"
                     : "") +
               "\n            {\n                uniform token info:id = \"UsdPreviewSurface\"\n"
               "                color3f inputs:diffuseColor = " +
               point(c) + "\n" + (skin ? "                bool inputs:dermis:skin = 1\n" : "") +
               "                token outputs:surface\n            }\n        }\n";
    };
    auto subset = [](const char* name, const std::vector<int>& faces, const char* binding) {
        return std::string("        def GeomSubset \"") + name +
               "\" (\n            prepend apiSchemas = [\"MaterialBindingAPI\"]\n        )\n"
               "        {\n            uniform token elementType = \"face\"\n"
               "            uniform token familyName = \"materialBind\"\n"
               "            int[] indices = " +
               list(faces, num) + "\n" +
               (binding ? std::string("            rel material:binding = <") + binding + ">\n"
                        : "") +
               "        }\n";
    };
    std::ofstream o(out.path = dir + "/head_subsets.usda");
    o << "#usda 1.0\n(\n    defaultPrim = \"World\"\n    metersPerUnit = 0.01\n"
      << "    upAxis = \"Y\"\n)\n\ndef Xform \"World\"\n{\n"
      << "    def Camera \"Cam\"\n    {\n        float focalLength = 50\n"
      << "        float horizontalAperture = 24\n        float verticalAperture = 24\n"
      << "        float2 clippingRange = (1, 100)\n"
      << "        double3 xformOp:translate = (0, 0.3, 10)\n"
      << "        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }\n"
      << "    def DomeLight \"Dome\"\n    {\n        float inputs:intensity = 1\n    }\n"
      << "    def Mesh \"Head\" (\n        prepend apiSchemas = [\"MaterialBindingAPI\"]\n    )\n"
      << "    {\n        uniform token subdivisionScheme = \"none\"\n"
      << "        int[] faceVertexCounts = " << list(m.faceVertexCounts, num) << "\n"
      << "        int[] faceVertexIndices = " << list(m.faceVertexIndices, num) << "\n"
      << "        point3f[] points = " << list(m.positions, point) << "\n"
      << "        rel material:binding = </World/Looks/Skin>\n"
      << subset("lips", lips, "/World/Looks/Lips") << subset("eyes", eyes, "/World/Looks/Eyes")
      << subset("chin", unbound, nullptr) << subset("stray", stray, "/World/Looks/Lips")
      << "    }\n    def Scope \"Looks\"\n    {\n"
      << material("Skin", kSkin, true) << material("Lips", kLips, false)
      << material("Eyes", kEyes, false) << "    }\n}\n";
    return out;
}

int id(const Image& img, int x, int y) {
    return int(std::lround(img.at(x, y)[0]));
}

} // namespace

TEST(GeomSubsets, HeadSkinLipsAndEyesGetTheirMaterialsThroughBothHydraPaths) {
    if (!fs::exists(kHead)) GTEST_SKIP() << "the head is absent (" << kHead << ")";
    const std::string dir = outPath("head");
    fs::create_directories(dir);
    const HeadStage stage = writeHeadStage(dir);
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const std::string out = dir + (sceneIndex ? "/sceneindex.exr" : "/delegate.exr");
        const RunResult r = hdrender(
            stage.path + " -o " + out + " --aov color,albedo,elementId,primId" +
            " --width 192 --height 192 --spp 1 --seed 1" + (sceneIndex ? " --scene-index" : ""));
        ASSERT_EQ(r.exitCode, 0) << r.output;
        EXPECT_NE(r.output.find("GeomSubset '/World/Head/stray': 1 face index(es) outside"),
                  std::string::npos)
            << "a subset naming a face that does not exist must be reported\n"
            << r.output;
        const std::string base = out.substr(0, out.size() - 4);
        const Image albedo = readExr(base + ".albedo.exr"),
                    element = readExr(base + ".elementId.exr"),
                    prim = readExr(base + ".primId.exr");
        std::map<int, int> pixels; // by subset

        for (int y = 0; y < albedo.height; ++y)
            for (int x = 0; x < albedo.width; ++x) {
                if (id(prim, x, y) < 0) continue;
                const int face = id(element, x, y);
                ASSERT_TRUE(face >= 0 && size_t(face) < stage.subsetOfFace.size())
                    << "elementId " << face << " is not an authored face";
                const int s = stage.subsetOfFace[size_t(face)];
                // The albedo AOV is the light a surface's layer lets through to its diffuse
                // base (a Fresnel transmittance, which varies with the angle, most at grazing
                // angles): nearer the subset's diffuseColor than the others'.
                const Vec3 got = albedo.rgb(x, y);
                const Vec3 colours[3] = {kSkin, kLips, kEyes};
                for (int k = 0; k < 3; ++k)
                    ASSERT_TRUE(k == s ||
                                glm::length(got - colours[s]) < glm::length(got - colours[k]))
                        << "pixel " << x << "," << y << " on face " << face << " (subset " << s
                        << ") has albedo " << got.x << " " << got.y << " " << got.z
                        << ", nearer to subset " << k << "'s material";
                ++pixels[s];
            }
        EXPECT_GT(pixels[0], 5000) << "skin";
        EXPECT_GT(pixels[1], 100) << "lips";
        EXPECT_GT(pixels[2], 100) << "eyes";
    }
}
