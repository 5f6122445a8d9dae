// The technique's comparison modes on a sphere with procedural bumps.
#include "common/bump_maps.h"
#include "common/render_helpers.h"

using namespace dermis;
using namespace dermis::test;

namespace {

struct BumpyScene {
    SceneDesc scene;
    CameraDesc camera;
};

BumpyScene bumpySphere(bool equalMaps) {
    const std::string dir = tempDir(equalMaps ? "skin-equal" : "skin");
    setenv("DERMIS_TEXTURE_CACHE", (dir + "/cache").c_str(), 1);
    const BumpMapPaths maps = writeBumpMaps(dir);
    BumpyScene b;
    SceneDesc& s = b.scene;
    MaterialDesc skin = MaterialDesc::defaultSkin();
    skin.specularNormal.texture = addNormalTexture(s, maps.specular);
    for (int k = 0; k < 3; ++k)
        skin.diffuseNormal[k].texture =
            addNormalTexture(s, equalMaps ? maps.specular : maps.channel[k]);
    if (equalMaps) {
        // Three distinct texture entries with identical content: the per-channel code path runs.
        for (int k = 0; k < 3; ++k) {
            TextureRef r = s.textures[skin.diffuseNormal[k].texture];
            r.fallback.w = 1.0f - 0.001f * k;
            s.textures.push_back(r);
            skin.diffuseNormal[k].texture = int(s.textures.size() - 1);
        }
    }
    MeshDesc sphere = makeSphere(1, 96, 48);
    for (Vec2& uv : sphere.uvs)
        uv *= Vec2(4, 2);
    addMesh(s, sphere, Mat4(1), addMaterial(s, skin), 1);
    s.lights.push_back(distantLight(Vec3(1, 0.5f, 0.6f), 3));
    b.camera = lookAtCamera(Vec3(0, 0, 3.2f), Vec3(0), 40);
    return b;
}

// Mean absolute difference between horizontally adjacent lit pixels: a measure of detail.
double detail(const Image& img, int channel) {
    double sum = 0;
    int n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 1; x < img.width; ++x) {
            const float a = img.at(x, y)[channel], b = img.at(x - 1, y)[channel];
            if (a > 0.02f && b > 0.02f) {
                sum += std::abs(a - b) / (0.5 * (a + b));
                ++n;
            }
        }
    return n ? sum / n : 0;
}

} // namespace

TEST(SkinModes, EqualDiffuseMapsGiveExactlyTheNormalMapImage) {
    const BumpyScene b = bumpySphere(true);
    RenderSettings rs;
    rs.width = rs.height = 48;
    rs.samplesPerPixel = 4;
    rs.shading.mode = ShadingMode::Wavelength;
    const Image wl = render(b.scene, b.camera, rs).color();
    rs.shading.mode = ShadingMode::NormalMap;
    rs.shading.normalMapChoice = NormalMapChoice::Specular;
    const Image nm = render(b.scene, b.camera, rs).color();
    EXPECT_EQ(wl.pixels, nm.pixels);
}

TEST(SkinModes, WavelengthBlursRedMoreThanBlueAndKeepsSpecularDetail) {
    const BumpyScene b = bumpySphere(false);
    RenderSettings rs;
    rs.width = rs.height = 96;
    rs.samplesPerPixel = 16;
    rs.shading.mode = ShadingMode::Wavelength;
    const Image wl = render(b.scene, b.camera, rs).color();
    rs.shading.mode = ShadingMode::NormalMap;
    const Image nm = render(b.scene, b.camera, rs).color();
    rs.shading.mode = ShadingMode::Geometry;
    const Image geo = render(b.scene, b.camera, rs).color();
    for (const Image* img : {&wl, &nm, &geo})
        EXPECT_TRUE(allFinite(*img));
    const double r = detail(wl, 0), g = detail(wl, 1), bl = detail(wl, 2);
    // Red is smoothest, blue keeps most detail; the single map has more than red; geometry least.
    EXPECT_LT(r, g);
    EXPECT_LT(g, bl);
    EXPECT_LT(r, detail(nm, 0));
    EXPECT_LT(detail(geo, 0), r);
    EXPECT_NE(wl.pixels, nm.pixels);
}

// The packed set's memory is reported for the material that has one (render stats), and only
// for it: the equal maps are one map, never packed.
TEST(SkinModes, WorldReportsTheMemoryOfEachMaterialsNormalSet) {
    const BumpyScene distinct = bumpySphere(false), equal = bumpySphere(true);
    World w;
    std::string error;
    ASSERT_TRUE(w.build(distinct.scene, WorldOptions(), &error)) << error;
    ASSERT_EQ(w.stats().materialMemory.size(), 1u);
    EXPECT_EQ(w.stats().materialMemory[0].material, distinct.scene.materials[0].name);
    // 128x128 to 1x1 (21845 texels), four 32-bit normals a texel.
    EXPECT_EQ(w.stats().materialMemory[0].normalSetBytes, size_t(21845) * 4 * 4);
    EXPECT_EQ(w.stats().textureBytes, w.stats().materialMemory[0].normalSetBytes);
    World e;
    ASSERT_TRUE(e.build(equal.scene, WorldOptions(), &error)) << error;
    EXPECT_TRUE(e.stats().materialMemory.empty());
}
