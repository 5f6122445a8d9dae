// The hybrid mode (render/hybrid_method.h): the wavelength shading for light that leaves the
// skin near where it entered, a coarse dipole cache for the rest. Checked against the
// wavelength mode (uniform light: the same image) and the random walk (across a shadow edge).
#include "common/bump_maps.h"
#include "common/render_helpers.h"

#include <gtest/gtest.h>

using namespace dermis;
using namespace dermis::test;

namespace {

// The albedo route's skin (Chiang et al.'s mapping, index-matched) in a scene in mm.
MaterialDesc skin(float specular = 0) {
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.diffuseColor.value = RGB(0.63f, 0.42f, 0.34f);
    m.specularIntensity.value = specular;
    m.scattering.unitsPerMm = 1;
    return m;
}

// A thick slab, top face at z = 20, 80 mm square.
SceneDesc slab(const MaterialDesc& m) {
    SceneDesc s;
    MeshDesc box = makeBox(1, true);
    for (Vec3& p : box.positions)
        p *= Vec3(40, 40, 20);
    addMesh(s, box, Mat4(1), addMaterial(s, m), 1);
    return s;
}

// The slab lit from straight above, with the light cut off for x < 0 by a black sheet 1 mm
// above it that the camera does not see; the mean of a 0.5 mm patch of the top at (x, 0).
RGB acrossShadowEdge(ShadingMode mode, float x, int spp) {
    SceneDesc s = slab(skin());
    MeshDesc sheet = makePlane(200);
    addMesh(s, sheet, glm::translate(Mat4(1), Vec3(-100, 0, 21)), addMaterial(s, lambert(RGB(0))),
            2);
    s.instances.back().visibleToCamera = false;
    s.lights.push_back(distantLight(Vec3(0, 0, 1), 3));
    const Vec3 at(x, 0, 20);
    return meanPixel(
        render(s, lookAtCamera(at + Vec3(0, 0.01f, 40), at, 0.7f), mediumSettings(mode, spp))
            .color());
}

} // namespace

// Under uniform light the far irradiance is the local irradiance, so the far part gives back
// exactly what the diffuse layer lost: the image is the wavelength mode's (within noise), and
// never brighter than the walk on the same medium (furnace-safe).
TEST(HybridMode, UniformLightGivesTheWavelengthShading) {
    SceneDesc s = slab(skin(0.18f));
    s.lights.push_back(uniformDome());
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 20), 30);
    const Rendered h = render(s, cam, mediumSettings(ShadingMode::Hybrid, 256));
    ASSERT_NE(h.renderer->hybridCache(), nullptr);
    EXPECT_GT(h.renderer->hybridCache()->stats().samples, 1000u);
    const RGB hybrid = meanPixel(h.color());
    const RGB wavelength =
        meanPixel(render(s, cam, mediumSettings(ShadingMode::Wavelength, 256)).color());
    const RGB walk =
        meanPixel(render(s, cam, mediumSettings(ShadingMode::SssRandomWalk, 1024)).color());
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: hybrid %.4f, wavelength %.4f, walk %.4f\n", c, hybrid[c],
                    wavelength[c], walk[c]);
        EXPECT_NEAR(hybrid[c], wavelength[c], 0.01f * wavelength[c]) << c;
        EXPECT_LE(hybrid[c], walk[c] * 1.03f + 0.002f) << c;
    }
}

// Light crosses a shadow edge below the surface. 1.5 mm inside the shadow the wavelength mode is
// black; the walk is not, red most; the hybrid mode is near the walk there, and 1.5 mm on
// the lit side it is darker than the wavelength mode, as the walk is (the light it lent).
TEST(HybridMode, LightCrossesAShadowEdgeAsInTheWalk) {
    const float d = 1.5f;
    const RGB waveDark = acrossShadowEdge(ShadingMode::Wavelength, -d, 64);
    const RGB hybridDark = acrossShadowEdge(ShadingMode::Hybrid, -d, 64);
    const RGB walkDark = acrossShadowEdge(ShadingMode::SssRandomWalk, -d, 1024);
    const RGB waveLit = acrossShadowEdge(ShadingMode::Wavelength, d, 64);
    const RGB hybridLit = acrossShadowEdge(ShadingMode::Hybrid, d, 64);
    const RGB walkLit = acrossShadowEdge(ShadingMode::SssRandomWalk, d, 1024);
    for (int c = 0; c < 3; ++c)
        std::printf("channel %d: shadow side wavelength %.4f hybrid %.4f walk %.4f; lit side "
                    "wavelength %.4f hybrid %.4f walk %.4f\n",
                    c, waveDark[c], hybridDark[c], walkDark[c], waveLit[c], hybridLit[c],
                    walkLit[c]);
    EXPECT_LT(maxComponent(waveDark), 1e-4f);
    EXPECT_GT(walkDark.x, 0.05f * walkLit.x); // the scene does show transport across the edge
    EXPECT_GT(hybridDark.x, 0.5f * walkDark.x);
    EXPECT_LT(hybridDark.x, 2.0f * walkDark.x);
    EXPECT_GT(hybridDark.x / hybridLit.x, hybridDark.z / hybridLit.z); // red reaches furthest
    EXPECT_LT(hybridLit.x, waveLit.x);
}

// The near part's normals. A channel's map is the normal blurred by that channel's whole
// profile, so the near part sharpens it by what the far part had blurred in. On a flat, evenly
// lit plane whose red map is tilted 10 degrees in the plane of a light 60 degrees off the
// normal (green and blue flat), the far part sees the mesh normal's irradiance, and red comes
// out as in the wavelength mode (the map without the sharpening: 13 to 26% off).
TEST(HybridMode, NearPartKeepsTheMapsTilt) {
    const std::string dir = tempDir("hybrid-tilt");
    setenv("DERMIS_TEXTURE_CACHE", (dir + "/cache").c_str(), 1);
    const float tilt = 10 * kPi / 180, light = 60 * kPi / 180;
    Image tilted(4, 4, 3), flat(4, 4, 3);
    for (int i = 0; i < 16; ++i) {
        tilted.setRgb(i % 4, i / 4, Vec3(std::sin(tilt), 0, std::cos(tilt)));
        flat.setRgb(i % 4, i / 4, Vec3(0, 0, 1));
    }
    writeNormalMap(dir + "/red.exr", tilted, false);
    writeNormalMap(dir + "/flat.exr", flat, false);
    SceneDesc s;
    MaterialDesc m = skin();
    m.diffuseNormal[0].texture = addNormalTexture(s, dir + "/red.exr");
    m.diffuseNormal[1].texture = m.diffuseNormal[2].texture =
        addNormalTexture(s, dir + "/flat.exr");
    addMesh(s, makePlane(200), Mat4(1), addMaterial(s, m), 1);
    s.lights.push_back(distantLight(Vec3(std::sin(light), 0, std::cos(light)), 3));
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 40), Vec3(0), 2);
    const RGB wavelength =
        meanPixel(render(s, cam, mediumSettings(ShadingMode::Wavelength, 64)).color());
    const RGB hybrid = meanPixel(render(s, cam, mediumSettings(ShadingMode::Hybrid, 64)).color());
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: wavelength %.4f, hybrid %.4f\n", c, wavelength[c], hybrid[c]);
        EXPECT_NEAR(hybrid[c], wavelength[c], 0.04f * wavelength[c]) << c;
    }
}

// Only skin has a medium: a mode that models one, asked of every material, leaves the others
// to their surface shading (no cache, the same image as the wavelength mode), where before
// the dipole added its light on top of a grey UsdPreviewSurface's own diffuse layer.
TEST(HybridMode, ModesWithAMediumLeaveOtherMaterialsAlone) {
    SceneDesc s = slab(MaterialDesc::fallback());
    s.lights.push_back(uniformDome());
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 20), 30);
    const Image wavelength = render(s, cam, mediumSettings(ShadingMode::Wavelength, 4)).color();
    for (ShadingMode mode :
         {ShadingMode::Hybrid, ShadingMode::SssDipole, ShadingMode::SssRandomWalk}) {
        const Rendered r = render(s, cam, mediumSettings(mode, 4));
        EXPECT_EQ(r.renderer->hybridCache(), nullptr) << shadingModeName(mode);
        EXPECT_EQ(r.renderer->dipoleCache(), nullptr) << shadingModeName(mode);
        EXPECT_EQ(r.color().pixels, wavelength.pixels) << shadingModeName(mode);
    }
}

TEST(HybridMode, FixedSeedRepeatsAndOtherModesBuildNoCache) {
    SceneDesc s = slab(skin(0.18f));
    s.lights.push_back(distantLight(Vec3(0.3f, 0.2f, 1), 2, 5));
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 20), 30);
    const Image a = render(s, cam, mediumSettings(ShadingMode::Hybrid, 4, 7)).color();
    const Image b = render(s, cam, mediumSettings(ShadingMode::Hybrid, 4, 7)).color();
    EXPECT_EQ(a.pixels, b.pixels);
    EXPECT_TRUE(allFinite(a));
    EXPECT_EQ(render(s, cam, mediumSettings(ShadingMode::Wavelength, 1)).renderer->hybridCache(),
              nullptr);
}
