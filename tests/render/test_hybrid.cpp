// The hybrid mode (render/hybrid_method.h): the wavelength shading for light that leaves the
// skin near where it entered, a coarse dipole cache for the rest. Checked against the
// wavelength mode (uniform light: the same image) and the random walk (across a shadow edge).
#include "common/bump_maps.h"
#include "common/render_helpers.h"
#include "core/rng.h"
#include "render/far_irradiance.h"
#include "render/walk_profile.h"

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

// A slab `thickness` mm thick (thick by default), 80 mm square, its top face at z = thickness / 2.
SceneDesc slab(const MaterialDesc& m, float thickness = 40) {
    SceneDesc s;
    MeshDesc box = makeBox(1, true);
    for (Vec3& p : box.positions)
        p *= Vec3(40, 40, 0.5f * thickness);
    addMesh(s, box, Mat4(1), addMaterial(s, m), 1);
    return s;
}

// The slab lit from straight above, with the light cut off for x < 0 by a black sheet 1 mm
// above it that the camera does not see.
SceneDesc shadowEdge() {
    SceneDesc s = slab(skin());
    MeshDesc sheet = makePlane(200);
    addMesh(s, sheet, glm::translate(Mat4(1), Vec3(-100, 0, 21)), addMaterial(s, lambert(RGB(0))),
            2);
    s.instances.back().visibleToCamera = false;
    s.lights.push_back(distantLight(Vec3(0, 0, 1), 3));
    return s;
}

// The mean of a 0.5 mm patch of the shadow edge's top at (x, 0).
RGB acrossShadowEdge(ShadingMode mode, float x, int spp) {
    const SceneDesc s = shadowEdge();
    const Vec3 at(x, 0, 20);
    return meanPixel(
        render(s, lookAtCamera(at + Vec3(0, 0.01f, 40), at, 0.7f), mediumSettings(mode, spp))
            .color());
}

} // namespace

// Under uniform light the far irradiance is the local irradiance, so the far part gives back
// exactly what the diffuse layer lost: the image is the wavelength mode's, its diffuse part
// raised by the walk's reflectance over the albedo (0.9 per cent in red; within noise), and
// never brighter than the walk on the same medium (furnace-safe).
TEST(HybridMode, UniformLightGivesTheWavelengthShading) {
    SceneDesc s = slab(skin(0.18f));
    s.lights.push_back(uniformDome());
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 20), 30);
    const Rendered h = render(s, cam, mediumSettings(ShadingMode::Hybrid, 256));
    ASSERT_NE(h.renderer->hybrid(), nullptr);
    EXPECT_GT(h.renderer->hybrid()->cache().stats().samples, 1000u);
    // What the set-up built, as `dermis render` prints it.
    EXPECT_NE(h.renderer->setupReport().find("hybrid: far irradiance at the samples"),
              std::string::npos)
        << h.renderer->setupReport();
    const RGB hybrid = meanPixel(h.color());
    const RGB wavelength =
        meanPixel(render(s, cam, mediumSettings(ShadingMode::Wavelength, 256)).color());
    const RGB walk =
        meanPixel(render(s, cam, mediumSettings(ShadingMode::SssRandomWalk, 1024)).color());
    const MaterialDesc m = skin();
    const RGB gain =
        WalkProfile(mediumFromMaterial(m.scattering, m.diffuseColor.value)).totalReflectance() /
        m.diffuseColor.value;
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: hybrid %.4f, wavelength %.4f (x gain %.4f), walk %.4f\n", c,
                    hybrid[c], wavelength[c], gain[c], walk[c]);
        EXPECT_NEAR(hybrid[c], gain[c] * wavelength[c], 0.005f * wavelength[c]) << c;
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
        EXPECT_EQ(r.renderer->hybrid(), nullptr) << shadingModeName(mode);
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
    EXPECT_EQ(render(s, cam, mediumSettings(ShadingMode::Wavelength, 1)).renderer->hybrid(),
              nullptr);
}

// The far irradiance between cache samples (far_irradiance.h): on a plane sampled at random
// (spacing 1), a slowly varying field comes back within its change over a mm; a sheet 0.5 mm behind
// it that faces the other way (the far side of a thin part) never mixes in, however bright;
// where only coarse samples (spacing 4) are, they answer; where none reaches, nothing does.
TEST(HybridMode, FarIrradianceFieldInterpolatesTheSamplesOfItsSide) {
    std::vector<IrradianceSample> samples;
    std::vector<FarValue> value;
    auto field = [](const Vec3& p) { return RGB(1 + 0.05f * p.x, 2, 0.5f); };
    auto at = [](const RGB& beyond, float kept = 1) {
        return FarValue{beyond, 0.5f * beyond, RGB(kept)};
    };
    Rng rng(5, 1);
    for (int i = 0; i < 1600; ++i) { // 40 x 40 mm, one sample per mm^2
        const Vec3 p(40 * rng.next() - 20, 40 * rng.next() - 20, 0);
        samples.push_back({p, 1.0f, RGB(0), Vec3(0, 0, 1)});
        value.push_back(at(field(p)));
        samples.push_back({p - Vec3(0, 0, 0.5f), 1.0f, RGB(0), Vec3(0, 0, -1)});
        value.push_back(at(RGB(1000), 0.2f));
    }
    for (int i = 0; i < 100; ++i) { // 40 x 40 mm beside it, one sample per 16 mm^2
        const Vec3 p(40 * rng.next() + 20, 40 * rng.next() - 20, 0);
        samples.push_back({p, 16.0f, RGB(0), Vec3(0, 0, 1)});
        value.push_back(at(RGB(7)));
    }
    const FarIrradianceField f(samples, value);
    EXPECT_EQ(f.size(), samples.size());
    for (float x = -15; x <= 15; x += 2.5f) {
        const Vec3 p(x, 0.3f * x, 0);
        FarValue got;
        ASSERT_TRUE(f.interpolate(p, Vec3(0, 0, 1), &got)) << x;
        for (int c = 0; c < 3; ++c) { // a mm of slope
            EXPECT_NEAR(got.beyond[c], field(p)[c], 0.05f) << "x " << x << " c " << c;
            EXPECT_NEAR(got.transmitted[c], 0.5f * field(p)[c], 0.025f) << "x " << x << " c " << c;
            EXPECT_NEAR(got.kept[c], 1.0f, 1e-5f) << "x " << x << " c " << c;
        }
    }
    FarValue coarse;
    ASSERT_TRUE(f.interpolate(Vec3(40, 0, 0), Vec3(0, 0, 1), &coarse));
    EXPECT_EQ(coarse.beyond, RGB(7));
    EXPECT_EQ(coarse.transmitted, RGB(3.5f));
    FarValue none;
    EXPECT_FALSE(f.interpolate(Vec3(0, 0, 30), Vec3(0, 0, 1), &none));
    EXPECT_FALSE(f.interpolate(Vec3(200, 0, 0), Vec3(0, 0, 1), &none));
}

// What a path vertex gets (interpolated between the samples) against the octree walk at that
// very point, across the shadow edge of the walk test: within 5 per cent of the lit side.
TEST(HybridMode, InterpolatedFarIrradianceMatchesTheOctreeWalk) {
    const SceneDesc s = shadowEdge();
    const Vec3 at(0, 0, 20);
    const Rendered r = render(s, lookAtCamera(at + Vec3(0, 0.01f, 40), at, 12),
                              mediumSettings(ShadingMode::Hybrid, 1));
    const HybridMethod* h = r.renderer->hybrid();
    ASSERT_NE(h, nullptr);
    const RGB albedo = skin().diffuseColor.value;
    const MaterialDesc& mat = r.world->material(0);
    const WalkProfile profile(mediumFromMaterial(mat.scattering, albedo));
    RGB litSide(0);
    std::vector<std::pair<RGB, RGB>> pairs;
    for (float x = -5; x <= 5; x += 0.37f) {
        Ray down;
        down.o = Vec3(x, 0.2f, 30);
        down.d = Vec3(0, 0, -1);
        SurfaceHit hit;
        ASSERT_TRUE(r.world->intersect(down, &hit));
        const RGB got = h->farLight(hit, hit.ng, albedo).beyond;
        const RGB want =
            h->cache().farIrradiance(hit.instance, hit.p, hit.ns, profile, 2.0f).beyond;
        pairs.push_back({got, want});
        litSide = glm::max(litSide, want);
    }
    RGB worst(0);
    for (const auto& [got, want] : pairs)
        worst = glm::max(worst, glm::abs(got - want) / litSide);
    std::printf("largest difference, of the lit side's: R %.3f G %.3f B %.3f\n", worst.x, worst.y,
                worst.z);
    EXPECT_LT(worst.x, 0.05f);
    EXPECT_LT(worst.y, 0.07f);
    EXPECT_LT(worst.z, 0.15f); // blue's far part is its shortest: 5% of blue's light
}

namespace {
RGB thinSlabTop(SceneDesc s, float thickness, ShadingMode mode, int spp) {
    const Vec3 at(0, 0, 0.5f * thickness);
    return meanPixel(
        render(s, lookAtCamera(at + Vec3(0, 0.01f, 40), at, 3), mediumSettings(mode, spp)).color());
}
} // namespace

// A thin part (render/walk_profile.h's slab table): a slab of skin 1 and 3 mm thick, lit from
// below, shows the light that crossed it on top as the walk does (the wavelength mode: black);
// under a uniform dome it reflects the slab's share and transmits the rest, as the walk does,
// and never more (furnace-safe).
TEST(HybridMode, ThinPartTransmitsAsTheWalk) {
    for (float t : {1.0f, 3.0f}) {
        SceneDesc lit = slab(skin(), t);
        lit.lights.push_back(distantLight(Vec3(0, 0, -1), 3));
        const RGB hybrid = thinSlabTop(lit, t, ShadingMode::Hybrid, 64);
        const RGB walk = thinSlabTop(lit, t, ShadingMode::SssRandomWalk, 512);
        const RGB wavelength = thinSlabTop(lit, t, ShadingMode::Wavelength, 16);
        SceneDesc dome = slab(skin(), t);
        dome.lights.push_back(uniformDome());
        const RGB hybridDome = thinSlabTop(dome, t, ShadingMode::Hybrid, 64);
        const RGB walkDome = thinSlabTop(dome, t, ShadingMode::SssRandomWalk, 512);
        EXPECT_LT(maxComponent(wavelength), 1e-4f) << t;
        for (int c = 0; c < 3; ++c) {
            std::printf("%.0f mm, channel %d: lit from below, hybrid %.4f walk %.4f; uniform dome, "
                        "hybrid %.4f walk %.4f\n",
                        t, c, hybrid[c], walk[c], hybridDome[c], walkDome[c]);
            EXPECT_NEAR(hybrid[c], walk[c], 0.06f * walk[c] + 0.002f) << t << " mm, " << c;
            EXPECT_NEAR(hybridDome[c], walkDome[c], 0.05f * walkDome[c]) << t << " mm, " << c;
            EXPECT_LE(hybridDome[c], walkDome[c] * 1.02f) << t << " mm, " << c;
        }
    }
}
