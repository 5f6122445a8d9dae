// Golden images: deterministic AOVs (normal, depth, ids) compared tightly,
// noisy beauty compared statistically (block means and a global z-test), so
// that compiler and flag differences in floating point do not break them.
// Regenerate with DERMIS_UPDATE_GOLDENS=1 (writes into tests/render/golden).
#include "common/bump_maps.h"
#include "common/render_helpers.h"

using namespace dermis;
using namespace dermis::test;

namespace {

struct GoldenScene {
    std::string name;
    SceneDesc scene;
    CameraDesc camera;
    RenderSettings settings;
};

std::vector<GoldenScene> scenes() {
    std::vector<GoldenScene> out;
    RenderSettings rs;
    rs.width = rs.height = 48;
    rs.samplesPerPixel = 64;
    rs.seed = 5;
    {
        GoldenScene g{"materials", {}, lookAtCamera(Vec3(0, -5, 2.5f), Vec3(0, 0, 0.3f)), rs};
        SceneDesc& s = g.scene;
        MaterialDesc metal = MaterialDesc::fallback();
        metal.diffuseColor.value = RGB(0.9f, 0.6f, 0.3f);
        metal.metallic.value = 1;
        metal.roughness.value = 0.3f;
        MaterialDesc coat = MaterialDesc::fallback();
        coat.diffuseColor.value = RGB(0.1f, 0.3f, 0.7f);
        coat.clearcoat.value = 1;
        addMesh(s, makeSphere(0.7f), glm::translate(Mat4(1), Vec3(-1.6f, 0, 0.7f)),
                addMaterial(s, MaterialDesc::defaultSkin()), 1);
        addMesh(s, makeSphere(0.7f), glm::translate(Mat4(1), Vec3(0, 0, 0.7f)),
                addMaterial(s, metal), 2);
        addMesh(s, makeSphere(0.7f), glm::translate(Mat4(1), Vec3(1.6f, 0, 0.7f)),
                addMaterial(s, coat), 3);
        addMesh(s, makePlane(10), Mat4(1), addMaterial(s, lambert(RGB(0.5f))), 4);
        LightDesc dome;
        dome.type = LightType::Dome;
        dome.intensity = 0.3f;
        s.lights.push_back(dome);
        s.lights.push_back(distantLight(Vec3(-1, -1, 2), 2, 0.53f));
        out.push_back(std::move(g));
    }
    {
        GoldenScene g{"subdiv_instances", {}, lookAtCamera(Vec3(3, -4, 4), Vec3(0)), rs};
        SceneDesc& s = g.scene;
        MeshDesc box = makeBox(0.5f);
        box.scheme = SubdivScheme::CatmullClark;
        box.refineLevel = 3;
        box.creaseIndices = {0, 1, 2, 3};
        box.creaseSharpness = {10, 2};
        s.meshes.push_back(box);
        for (int i = 0; i < 4; ++i) {
            InstanceDesc inst;
            inst.mesh = 0;
            inst.transform =
                glm::translate(Mat4(1), Vec3((i % 2) * 1.4f - 0.7f, (i / 2) * 1.4f - 0.7f, 0));
            inst.primId = 10;
            inst.instanceId = uint32_t(i);
            s.instances.push_back(inst);
        }
        LightDesc rect;
        rect.type = LightType::Rect;
        rect.width = rect.height = 2;
        rect.intensity = 4;
        rect.transform = glm::translate(Mat4(1), Vec3(0, 0, 3));
        s.lights.push_back(rect);
        LightDesc cyl;
        cyl.type = LightType::Cylinder;
        cyl.radius = 0.1f;
        cyl.length = 3;
        cyl.intensity = 3;
        cyl.transform = glm::translate(Mat4(1), Vec3(0, -2, 1));
        s.lights.push_back(cyl);
        LightDesc sph;
        sph.type = LightType::Sphere;
        sph.radius = 0.2f;
        sph.intensity = 10;
        sph.enableColorTemperature = true;
        sph.colorTemperature = 3000;
        sph.transform = glm::translate(Mat4(1), Vec3(2, 1, 1));
        s.lights.push_back(sph);
        out.push_back(std::move(g));
    }
    {
        // The technique's three modes on a sphere with procedural bumps under a distant light.
        const std::string dir = tempDir("golden-skin");
        const BumpMapPaths maps = writeBumpMaps(dir);
        SceneDesc s;
        MaterialDesc skin = MaterialDesc::defaultSkin();
        skin.specularNormal.texture = addNormalTexture(s, maps.specular);
        for (int k = 0; k < 3; ++k)
            skin.diffuseNormal[k].texture = addNormalTexture(s, maps.channel[k]);
        MeshDesc sphere = makeSphere(1, 96, 48);
        for (Vec2& uv : sphere.uvs)
            uv *= Vec2(4, 2);
        addMesh(s, sphere, Mat4(1), addMaterial(s, skin), 1);
        s.lights.push_back(distantLight(Vec3(1, 0.5f, 0.6f), 3, 0.53f));
        for (ShadingMode mode :
             {ShadingMode::Wavelength, ShadingMode::NormalMap, ShadingMode::Geometry}) {
            GoldenScene g{std::string("skin_") + shadingModeName(mode), s,
                          lookAtCamera(Vec3(0, 0, 3.2f), Vec3(0), 40), rs};
            g.settings.shading.mode = mode;
            out.push_back(std::move(g));
        }
    }
    return out;
}

Image readOrEmpty(const std::string& path) {
    Image img;
    if (!readImage(path, img).ok) img = Image();
    return img;
}

void compareStatistical(const Image& a, const Image& ref, const std::string& what) {
    ASSERT_EQ(a.width, ref.width);
    ASSERT_EQ(a.height, ref.height);
    // Global z-test on the mean difference.
    double sum = 0, sum2 = 0;
    const size_t n = a.pixels.size();
    for (size_t i = 0; i < n; ++i) {
        const double d = a.pixels[i] - ref.pixels[i];
        sum += d;
        sum2 += d * d;
    }
    const double mean = sum / n, var = std::max(sum2 / n - mean * mean, 1e-12);
    EXPECT_LT(std::abs(mean) / std::sqrt(var / n), 4.0) << what;
    // 8x8 block means within 4% (+0.004) of the reference.
    for (int by = 0; by < a.height / 8; ++by)
        for (int bx = 0; bx < a.width / 8; ++bx)
            for (int c = 0; c < a.channels; ++c) {
                double ma = 0, mr = 0;
                for (int y = by * 8; y < by * 8 + 8; ++y)
                    for (int x = bx * 8; x < bx * 8 + 8; ++x) {
                        ma += a.at(x, y)[c];
                        mr += ref.at(x, y)[c];
                    }
                ma /= 64;
                mr /= 64;
                EXPECT_NEAR(ma, mr, 0.04 * mr + 0.004)
                    << what << " block " << bx << "," << by << " c" << c;
            }
}

void compareExact(const Image& a, const Image& ref, const std::string& what, float tol,
                  double allowedFraction) {
    ASSERT_EQ(a.pixels.size(), ref.pixels.size()) << what;
    size_t bad = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
        const float x = a.pixels[i], y = ref.pixels[i];
        const bool same = (std::isinf(x) && std::isinf(y)) ||
                          std::abs(x - y) <= tol * std::max(1.0f, std::abs(y));
        bad += !same;
    }
    // Silhouette pixels may flip between builds whose floating point differs.
    EXPECT_LE(double(bad) / a.pixels.size(), allowedFraction)
        << what << ": " << bad << " values differ";
}

} // namespace

TEST(Golden, ScenesMatchTheirReferences) {
    const bool update = std::getenv("DERMIS_UPDATE_GOLDENS") != nullptr;
    for (const GoldenScene& g : scenes()) {
        const Rendered r = render(g.scene, g.camera, g.settings);
        for (Aov aov : {Aov::Color, Aov::Normal, Aov::Depth, Aov::PrimId, Aov::InstanceId}) {
            Image img = r.renderer->film().resolve(aov);
            if (aov == Aov::Depth)
                for (float& v : img.pixels)
                    if (!std::isfinite(v)) v = -1;
            const std::string path =
                std::string(DERMIS_GOLDEN_DIR) + "/" + g.name + "." + aovName(aov) + ".exr";
            if (update) {
                ASSERT_EQ(writeImageAtomic(path, img, 32), "");
                continue;
            }
            const Image ref = readOrEmpty(path);
            ASSERT_FALSE(ref.empty())
                << "missing golden " << path << " (run with DERMIS_UPDATE_GOLDENS=1)";
            const std::string what = g.name + " " + aovName(aov);
            if (aov == Aov::Color)
                compareStatistical(img, ref, what);
            else
                compareExact(img, ref, what, aov == Aov::Normal || aov == Aov::Depth ? 1e-3f : 0.0f,
                             0.01);
        }
    }
}
