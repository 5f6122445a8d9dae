// The random-walk reference against an independent 1D simulation of the same medium.
#include "common/render_helpers.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "render/medium.h"

using namespace dermis;
using namespace dermis::test;

namespace {

MaterialDesc skinMedium(RGB sigmaSPrime, RGB sigmaA, float eta = 1.4f) {
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.specularIntensity.value = 0; // no specular layer on top
    m.scattering.eta = eta;
    m.scattering.useCoefficients = true;
    m.scattering.sigmaSPrimeMm = sigmaSPrime;
    m.scattering.sigmaAMm = sigmaA;
    m.scattering.unitsPerMm = 1; // the scene is in millimetres
    return m;
}

// Total diffuse reflectance of a half-space with isotropic scattering, light
// entering with a cosine-weighted direction, reflected back inside at the
// boundary with the Fresnel probability for eta: analog Monte Carlo in depth only.
double halfSpaceReflectance(float sigmaS, float sigmaA, float eta, int photons, uint64_t seed) {
    Rng rng(seed, 77);
    const float sigmaT = sigmaS + sigmaA;
    int escaped = 0;
    for (int i = 0; i < photons; ++i) {
        float z = 0, mu = -std::sqrt(rng.next()); // going down
        for (int k = 0; k < 100000; ++k) {
            const float t = -std::log(std::max(1 - rng.next(), 1e-30f)) / sigmaT;
            z += mu * t;
            if (z > 0) {
                if (rng.next() >= fresnelDielectric(mu, eta, 1)) {
                    ++escaped;
                    break;
                }
                z = -z; // mirrored at the boundary: the rest of the flight goes back down
                mu = -mu;
            }
            if (rng.next() >= sigmaS / sigmaT) break; // absorbed
            mu = 1 - 2 * rng.next();                  // isotropic
        }
    }
    return double(escaped) / photons;
}

SceneDesc slabScene(const MaterialDesc& m, float halfSize, float thicknessHalf) {
    SceneDesc s;
    MeshDesc box = makeBox(1, true); // flat up to its edges
    for (Vec3& p : box.positions)
        p *= Vec3(halfSize, halfSize, thicknessHalf);
    addMesh(s, box, Mat4(1), addMaterial(s, m), 1);
    return s;
}

} // namespace

class SemiInfiniteSlab : public ::testing::TestWithParam<float> {};

TEST_P(SemiInfiniteSlab, MatchesA1DSimulation) {
    const float eta = GetParam();
    const RGB sS(0.74f, 0.88f, 1.01f), sA(0.032f, 0.17f, 0.48f); // Skin1, per mm
    SceneDesc s = slabScene(skinMedium(sS, sA, eta), 50, 25);
    s.lights.push_back(uniformDome());
    RenderSettings rs;
    rs.width = rs.height = 4;
    rs.samplesPerPixel = 2048;
    rs.maxDepth = 16;
    rs.shading.mode = ShadingMode::SssRandomWalk;
    const Rendered r = render(s, lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 25), 1.0f), rs);
    const Image img = r.color();
    RGB mean(0);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x)
            mean += img.rgb(x, y) / 16.0f;
    for (int c = 0; c < 3; ++c) {
        const double ref = halfSpaceReflectance(sS[c], sA[c], eta, 200000, 3 + c);
        EXPECT_NEAR(mean[c], ref, 0.03 * ref + 0.003) << "channel " << c;
        std::printf("eta %.2f channel %d: random walk %.4f, 1D reference %.4f\n", eta, c, mean[c],
                    ref);
        EXPECT_LE(mean[c], 1.0f);
    }
    EXPECT_GT(r.renderer->counters().mediumRays, 0u);
}

// Index-matched, and skin's 1.4 (internal reflection makes the medium darker).
INSTANTIATE_TEST_SUITE_P(Eta, SemiInfiniteSlab, ::testing::Values(1.0f, 1.4f));

TEST(Subsurface, ThinSlabTransmitsAndSeedsRepeat) {
    const RGB sS(0.74f, 0.88f, 1.01f), sA(0.032f, 0.17f, 0.48f);
    SceneDesc s = slabScene(skinMedium(sS, sA), 20, 0.25f);
    LightDesc below; // a distant light from underneath only
    below.type = LightType::Distant;
    below.angleDegrees = 0;
    below.intensity = 3;
    below.transform = lookAt(Vec3(0), Vec3(0, 0, 1), Vec3(0, 1, 0)); // emits along +z, from below
    s.lights.push_back(below);
    RenderSettings rs;
    rs.width = rs.height = 4;
    rs.samplesPerPixel = 256;
    rs.shading.mode = ShadingMode::SssRandomWalk;
    const CameraDesc cam = lookAtCamera(Vec3(0, 0.01f, 30), Vec3(0), 1.0f);
    const Image a = render(s, cam, rs).color();
    const Image b = render(s, cam, rs).color();
    EXPECT_EQ(a.pixels, b.pixels);
    float red = 0;
    for (int i = 0; i < 16; ++i)
        red += a.pixels[i * 3];
    EXPECT_GT(red / 16, 0.01f); // light came through the 0.5 mm slab
    EXPECT_TRUE(allFinite(a));
}

TEST(Subsurface, OpenMeshesAreReported) {
    SceneDesc s;
    addMesh(s, makePlane(2), Mat4(1), addMaterial(s, MaterialDesc::defaultSkin()), 1);
    addMesh(s, makeBox(1), glm::translate(Mat4(1), Vec3(5, 0, 0)),
            addMaterial(s, MaterialDesc::defaultSkin()), 2);
    World w;
    std::string err;
    ASSERT_TRUE(w.build(s, WorldOptions(), &err));
    const std::vector<std::string> open = w.openSkinMeshes();
    ASSERT_EQ(open.size(), 1u);
    EXPECT_EQ(open[0], "plane");
}

namespace {

// The albedo route's medium (the Chiang et al. 2016 mapping), index-matched, in a scene in mm.
MaterialDesc albedoRouteSkin(const RGB& albedo, float specular) {
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.diffuseColor.value = albedo;
    m.specularIntensity.value = specular;
    m.scattering.unitsPerMm = 1;
    return m;
}

// Mean pixel of a thick slab seen from above in one mode.
RGB slabMean(const MaterialDesc& m, ShadingMode mode, const LightDesc& light, int spp,
             float fovDegrees = 4, uint64_t seed = 0) {
    SceneDesc s = slabScene(m, 50, 25);
    s.lights.push_back(light);
    RenderSettings rs = mediumSettings(mode, spp, seed);
    rs.dipole.sampleSpacingMm = 0.5f;
    return meanPixel(
        render(s, lookAtCamera(Vec3(0, 0.01f, 60), Vec3(0, 0, 25), fovDegrees), rs).color());
}

} // namespace

// The albedo route's walk against an independent simulation of the coefficients it maps to:
// the 1D half-space above, with sigma_s and sigma_a from mediumFromMaterial (index-matched).
// Its reflectance then comes out near the albedo the mapping inverts (Chiang et al.'s fit).
TEST(Subsurface, AlbedoRouteSlabMatchesA1DSimulationOfItsCoefficients) {
    const RGB albedo(0.63f, 0.42f, 0.34f);
    const MaterialDesc m = albedoRouteSkin(albedo, 0);
    const Medium medium = mediumFromMaterial(m.scattering, albedo);
    ASSERT_EQ(medium.eta, 1.0f); // the albedo route is index-matched
    const RGB walk = slabMean(m, ShadingMode::SssRandomWalk, uniformDome(), 2048);
    for (int c = 0; c < 3; ++c) {
        const double ref = halfSpaceReflectance(
            medium.sigmaS[c], medium.sigmaT[c] - medium.sigmaS[c], 1.0f, 200000, 11 + c);
        std::printf("channel %d: walk %.4f, 1D simulation %.4f, albedo %.4f\n", c, walk[c], ref,
                    albedo[c]);
        EXPECT_NEAR(walk[c], ref, 0.03 * ref + 0.003) << "channel " << c;
        EXPECT_NEAR(walk[c], albedo[c], 0.05 * albedo[c]) << "channel " << c;
    }
}

// Every mode sees the same boundary: light that passes the specular layer is weighted
// (1 - E(mu_o)) (1 - E(mu_i)) / (1 - E_avg) whether a diffuse layer or the walk carries it
// below. With the walk's medium mapped from the same albedo, the diffuse layer and the walk
// agree under uniform light and under a grazing light (where (1 - E(mu_i)) matters: without
// it at the walk's exit, the walk came out brighter than the diffuse layer).
TEST(Subsurface, WalkAndDiffuseLayerSeeTheSameBoundary) {
    const RGB albedo(0.63f, 0.42f, 0.34f);
    const MaterialDesc m = albedoRouteSkin(albedo, 1.0f); // a strong specular layer
    LightDesc grazing = distantLight(Vec3(std::sin(1.35f), 0, std::cos(1.35f)), 3, 0);
    for (const LightDesc& light : {uniformDome(), grazing}) {
        // The specular reflection itself is the same Bsdf in both modes: compare what is
        // left, in the wavelength mode with and without the diffuse layer.
        MaterialDesc noDiffuse = m;
        noDiffuse.diffuseColor.value = RGB(0);
        const RGB spec = slabMean(noDiffuse, ShadingMode::Wavelength, light, 256);
        const RGB diffuse = slabMean(m, ShadingMode::Wavelength, light, 256) - spec;
        const RGB walk = slabMean(m, ShadingMode::SssRandomWalk, light, 4096) - spec;
        for (int c = 0; c < 3; ++c) {
            std::printf("%s, channel %d: diffuse layer %.4f, walk %.4f\n",
                        light.type == LightType::Dome ? "dome" : "grazing", c, diffuse[c], walk[c]);
            EXPECT_NEAR(walk[c], diffuse[c], 0.05 * diffuse[c] + 0.002) << "channel " << c;
        }
    }
}

// The two references on one medium (Skin1, eta 1.4, a flat slab under uniform light): the
// dipole's diffusion approximation against the walk's transport. Measured here: red 5% low,
// green 5% and blue 14% high (the classical dipole overestimates the reflectance of strongly
// absorbing media); the test allows 25%, so that a dipole on another medium or light fails.
TEST(Subsurface, DipoleAgreesWithTheWalkOnOneMedium) {
    MaterialDesc m = skinMedium(RGB(0.74f, 0.88f, 1.01f), RGB(0.032f, 0.17f, 0.48f), 1.4f);
    // The pixels see 25 mm of the slab: enough irradiance samples that their placement and
    // noise average out (at 2.5 mm the dipole's figure moves by 15% from seed to seed).
    const RGB walk = slabMean(m, ShadingMode::SssRandomWalk, uniformDome(), 1024, 40);
    const RGB dipole = slabMean(m, ShadingMode::SssDipole, uniformDome(), 4, 40);
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: walk %.4f, dipole %.4f\n", c, walk[c], dipole[c]);
        EXPECT_NEAR(dipole[c], walk[c], 0.25 * walk[c]) << "channel " << c;
    }
}
