#include "common/render_helpers.h"
#include "core/rng.h"
#include "render/dipole.h"
#include "render/dipole_cache.h"
#include "render/hybrid_method.h"

#include "render/walk_profile.h"

#include <gtest/gtest.h>

using namespace dermis;
using namespace dermis::test;

namespace {
DipoleMedium skin1() {
    DipoleMedium m; // Jensen et al. 2001 Skin1, per mm (the scene in mm)
    m.sigmaSPrime = RGB(0.74f, 0.88f, 1.01f);
    m.sigmaA = RGB(0.032f, 0.17f, 0.48f);
    m.eta = 1.3f;
    return m;
}
} // namespace

// Far away the profile is 0, never inf x 0 (r^2 and d^3 overflow float before the exponential
// is 0; the scene fuzzer found the NaN).
TEST(Dipole, ProfileVanishesFarAwayWithoutOverflow) {
    for (const DipoleMedium& m : {skin1(), DipoleMedium{RGB(1), RGB(0), 1.0f}})
        for (float r : {1e13f, 1e20f, 3e38f, kInfinity}) {
            const RGB v = DipoleProfile(m).rd(r);
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(v[c], 0.0f) << "r " << r << " channel " << c;
        }
}

TEST(Dipole, ProfileIntegratesToTheClosedFormTotal) {
    const DipoleProfile p(skin1());
    // int_0^inf R_d(r) 2 pi r dr, on a log-spaced grid (the profile is sharply peaked at 0).
    RGB sum(0);
    double r0 = 0;
    for (int i = 1; i <= 200000; ++i) {
        const double r1 = 1e-6 * std::pow(1.0001, i);
        const double rm = 0.5 * (r0 + r1);
        sum += p.rd(float(rm)) * float(2 * kPi * rm * (r1 - r0));
        r0 = r1;
        if (r1 > 200) break;
    }
    const RGB closed = p.totalReflectance();
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(sum[c], closed[c], 0.01f * closed[c]) << c;
        EXPECT_LT(closed[c], 1.0f);
        EXPECT_GT(closed[c], 0.0f);
    }
    // Red light goes further: its profile is wider.
    EXPECT_GT(p.rd(2.0f).x / p.rd(0.1f).x, p.rd(2.0f).z / p.rd(0.1f).z);
}

// The closed form of the part of R_d within a radius against the same numeric integral.
TEST(Dipole, ReflectanceWithinARadiusIntegratesTheProfile) {
    const DipoleProfile p(skin1());
    for (float radius : {0.3f, 2.0f, 10.0f}) {
        RGB sum(0);
        double r0 = 0;
        for (int i = 1; i <= 200000; ++i) {
            const double r1 = std::min(1e-6 * std::pow(1.0001, i), double(radius));
            const double rm = 0.5 * (r0 + r1);
            sum += p.rd(float(rm)) * float(2 * kPi * rm * (r1 - r0));
            r0 = r1;
            if (r1 >= radius) break;
        }
        const RGB closed = p.reflectanceWithin(radius);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(closed[c], sum[c], 0.01f * sum[c]) << "radius " << radius << " " << c;
    }
    const RGB all = p.reflectanceWithin(1e6f), total = p.totalReflectance();
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(all[c], total[c], 1e-4f * total[c]) << c;
    // Red leaves further from where it entered: less of it within 2 mm.
    const RGB near = p.reflectanceWithin(2.0f);
    EXPECT_LT(near.x / total.x, near.z / total.z);
}

namespace {
// Samples at 0.5 mm spacing on a 40 mm square at height z (outward normal n), irradiance e(p).
template <class E>
void addSheet(std::vector<IrradianceSample>& out, float z, E&& e, const Vec3& n = Vec3(0, 0, 1)) {
    for (int y = 0; y < 80; ++y)
        for (int x = 0; x < 80; ++x) {
            const Vec3 p(0.5f * x - 20 + 0.25f, 0.5f * y - 20 + 0.25f, z);
            out.push_back({p, 0.25f, e(p), n});
        }
}
// The far light's definition, summed over every sample: the far side of a thin part (behind
// x's tangent plane, facing away) is transmitted light, weighted by the transmission density;
// on x's side nothing within the radius counts, and beyond it a sample counts by how much it
// faces n's side.
IrradianceTree::FarLight farLightBruteForce(const std::vector<IrradianceSample>& samples,
                                            const Vec3& x, const Vec3& n, const RadialProfile& prof,
                                            float radius) {
    RGB power(0), weight(0);
    IrradianceTree::FarLight light;
    for (const IrradianceSample& s : samples) {
        const Vec3 d = s.p - x;
        const float facing = glm::dot(s.n, n);
        if (glm::dot(d, n) < 0 && facing <= 0) {
            const RGB t = prof.transmissionDensity(glm::length(d));
            light.transmitted += t * s.irradiance * s.area;
            light.throughWeight += t * s.area;
            continue;
        }
        if (glm::length(d) <= radius) continue;
        const float agree = std::max(facing, 0.0f);
        power += agree * prof.rd(glm::length(d)) * s.irradiance * s.area;
        weight += agree * prof.rd(glm::length(d)) * s.area;
    }
    light.beyond = power / weight;
    return light;
}
RGB farMeanBruteForce(const std::vector<IrradianceSample>& samples, const Vec3& x, const Vec3& n,
                      const RadialProfile& prof, float radius) {
    return farLightBruteForce(samples, x, n, prof, radius).beyond;
}
} // namespace

// The hybrid mode's far term: a mean of the irradiance beyond the near region, weighted by the
// profile. Uniform irradiance gives itself back; across a shadow edge the dark side receives
// some of the lit side's light, red the most; the far side of a thin sheet is light that
// crosses it, the walk's slab transmittance.
TEST(Dipole, FarIrradianceIsTheProfileWeightedMeanBeyondTheNearRegion) {
    const DipoleProfile prof(skin1());
    const Vec3 up(0, 0, 1);
    std::vector<IrradianceSample> uniform;
    addSheet(uniform, 0, [](const Vec3&) { return RGB(2.5f); });
    const IrradianceTree u(uniform);
    const RGB same = u.farIrradiance(Vec3(3, 1, 0), up, prof, 2.0f, 0.05f).beyond;
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(same[c], 2.5f, 1e-4f) << c;

    std::vector<IrradianceSample> edge; // lit for x > 0
    addSheet(edge, 0, [](const Vec3& p) { return RGB(p.x > 0 ? 1.0f : 0.0f); });
    const IrradianceTree e(edge);
    const Vec3 dark(-2.5f, 0.1f, 0);
    const RGB far = e.farIrradiance(dark, up, prof, 2.0f, 0.05f).beyond;
    const RGB brute = farMeanBruteForce(edge, dark, up, prof, 2.0f);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(far[c], brute[c], 0.03f * brute[c]) << c;
        EXPECT_GT(far[c], 0.0f) << c;
        EXPECT_LT(far[c], 0.5f) << c;
    }
    EXPECT_GT(far.x, far.z); // red's profile reaches further into the lit side
    // At the hybrid's looser criterion (HybridSettings: 0.2 sr), on either side of the edge:
    // within 2 per cent in red, 5 in green, 12 in blue (whose far part is a twentieth of its
    // light), clusters standing for samples across the near radius. 0.4 sr would be 12, 26
    // and 48 per cent off on the dark side.
    const float sa = HybridSettings::coarseCache().maxSolidAngle;
    for (const Vec3& at : {dark, Vec3(2.5f, 0.1f, 0)}) {
        const RGB loose = e.farIrradiance(at, up, prof, 2.0f, sa).beyond;
        const RGB exact = farMeanBruteForce(edge, at, up, prof, 2.0f);
        const RGB tolerance(0.02f, 0.05f, 0.12f);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(loose[c], exact[c], tolerance[c] * exact[c])
                << "x " << at.x << " channel " << c;
    }

    // A sheet lit from behind, 1 mm below a dark one: the light that crosses is the sum over
    // the back sheet, the walk's slab transmittance at 1 mm where the back is lit all over (the
    // octree's clusters at the hybrid's criterion within 2 per cent of the exact sum, 4 in
    // blue, whose density falls fastest), and none of it in the mean.
    std::vector<IrradianceSample> thin;
    addSheet(thin, 0, [](const Vec3&) { return RGB(0); });
    addSheet(
        thin, -1, [](const Vec3&) { return RGB(2); }, Vec3(0, 0, -1));
    const IrradianceTree t(thin);
    const Vec3 front(0.1f, 0.1f, 0);
    MaterialDesc walkSkin = MaterialDesc::defaultSkin();
    walkSkin.scattering.unitsPerMm = 1;
    const WalkProfile walk(mediumFromMaterial(walkSkin.scattering, RGB(0.63f, 0.42f, 0.34f)));
    const IrradianceTree::FarLight through = t.farIrradiance(front, up, walk, 2.0f, sa);
    const IrradianceTree::FarLight throughBrute = farLightBruteForce(thin, front, up, walk, 2.0f);
    const RGB slab = walk.slabTransmittance(1);
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: through the sheet %.4f (exact sum %.4f), slab transmittance x 2 "
                    "%.4f\n",
                    c, through.transmitted[c], throughBrute.transmitted[c], 2 * slab[c]);
        const float clusters = c == 2 ? 0.04f : 0.02f;
        EXPECT_NEAR(through.transmitted[c], throughBrute.transmitted[c],
                    clusters * throughBrute.transmitted[c])
            << c;
        EXPECT_NEAR(through.throughWeight[c], slab[c], 0.03f * slab[c]) << c;
        EXPECT_NEAR(through.transmitted[c], 2 * slab[c], 0.03f * 2 * slab[c]) << c;
        EXPECT_EQ(through.beyond[c], 0.0f) << c;
    }
    // A part that ends transmits less: the back sheet cut where the point is gives about half.
    std::vector<IrradianceSample> edge2;
    for (const IrradianceSample& s : thin)
        if (s.p.z == 0 || s.p.x < 0.1f) edge2.push_back(s);
    const RGB half = IrradianceTree(edge2).farIrradiance(front, up, walk, 2.0f, sa).transmitted;
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(half[c], 0.35f * through.transmitted[c]) << c;
        EXPECT_LT(half[c], 0.65f * through.transmitted[c]) << c;
    }

    // The lit walls of a crease within the radius, facing the same side (45 degrees off n),
    // are near however far off the tangent plane: they change nothing.
    std::vector<IrradianceSample> crease;
    addSheet(crease, 0, [](const Vec3&) { return RGB(0.2f); });
    const IrradianceTree flat(crease);
    const Vec3 bottom(0.1f, 0, 0);
    for (float y = -1.5f; y <= 1.5f; y += 0.5f)
        for (float z = 0.25f; z <= 1.25f; z += 0.5f)
            if (glm::length(Vec3(z, y, z) - bottom) < 1.9f)
                crease.push_back({Vec3(z, y, z), 0.25f, RGB(1), glm::normalize(Vec3(-1, 0, 1))});
    const RGB withWalls =
        IrradianceTree(crease).farIrradiance(bottom, up, prof, 2.0f, 0.05f).beyond;
    const RGB withoutWalls = flat.farIrradiance(bottom, up, prof, 2.0f, 0.05f).beyond;
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(withWalls[c], withoutWalls[c], 1e-3f * withoutWalls[c]) << c;

    // Beyond the radius, across a fold: a lit wall 3 mm off, at right angles to the surface,
    // faces none of x's side and adds nothing (its light reaches x around the fold, through
    // the medium, not across the air); tilted back to face 60 degrees off n, it counts by the
    // cosine (the definition's mean, the octree's clusters carrying their mean normal).
    auto withWall = [&](const Vec3& wallNormal) {
        std::vector<IrradianceSample> fold = crease;
        fold.resize(6400); // the sheet alone
        for (float y = -6; y <= 6; y += 0.5f)
            for (float h = 0.25f; h <= 6; h += 0.5f)
                fold.push_back(
                    {Vec3(3 + h * wallNormal.z, y, -h * wallNormal.x), 0.25f, RGB(1), wallNormal});
        return fold;
    };
    const std::vector<IrradianceSample> upright = withWall(Vec3(-1, 0, 0));
    const RGB acrossUpright =
        IrradianceTree(upright).farIrradiance(bottom, up, prof, 2.0f, 0.05f).beyond;
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(acrossUpright[c], withoutWalls[c], 1e-3f * withoutWalls[c]) << c;
    const std::vector<IrradianceSample> tilted =
        withWall(glm::normalize(Vec3(-std::sqrt(3.0f), 0, 1)));
    const RGB acrossTilted =
        IrradianceTree(tilted).farIrradiance(bottom, up, prof, 2.0f, 0.05f).beyond;
    const RGB tiltedBrute = farMeanBruteForce(tilted, bottom, up, prof, 2.0f);
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(acrossTilted[c], 1.05f * withoutWalls[c]) << c;
        EXPECT_NEAR(acrossTilted[c], tiltedBrute[c], 0.03f * tiltedBrute[c]) << c;
    }
}

TEST(Dipole, HierarchicalSumMatchesTheBruteForceSum) {
    // A lit disk of samples (1 mm spacing on a 60 mm square), exitance at a few points.
    std::vector<IrradianceSample> samples;
    Rng rng(4, 4);
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 60; ++x) {
            const Vec3 p(x - 30 + rng.next() - 0.5f, y - 30 + rng.next() - 0.5f, 0);
            samples.push_back({p, 1.0f, RGB(1 + 0.5f * std::sin(p.x * 0.3f))});
        }
    const IrradianceTree tree(samples);
    const DipoleProfile prof(skin1());
    long visitedTotal = 0;
    for (const Vec3& x : {Vec3(0), Vec3(10, -5, 0), Vec3(28, 28, 0)}) {
        int visited = 0;
        const RGB h = tree.radiantExitance(x, prof, 0.05f, &visited);
        const RGB b = tree.bruteForce(x, prof);
        visitedTotal += visited;
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(h[c], b[c], 0.02f * b[c]) << c;
    }
    EXPECT_LT(visitedTotal, 3 * 3600); // fewer nodes than samples: the hierarchy pays
}

TEST(Dipole, BadSamplesAreIgnored) {
    std::vector<IrradianceSample> s = {{Vec3(NAN), 1, RGB(1)},
                                       {Vec3(0), -1, RGB(1)},
                                       {Vec3(1, 0, 0), 1, RGB(INFINITY)},
                                       {Vec3(0, 1, 0), 1, RGB(1)}};
    const IrradianceTree t(s);
    EXPECT_EQ(t.size(), 1u);
    const RGB m = t.radiantExitance(Vec3(0), DipoleProfile(skin1()), 0.1f);
    EXPECT_TRUE(isFinite(m));
}

namespace {

// A thick Skin1 slab (mm) under a uniform white dome, in a render mode, seen from above.
struct SlabRender {
    Rendered r;
    RGB mean{0};
    MaterialDesc mat;
};

SlabRender renderSlab(ShadingMode mode, int spp, uint64_t seed = 0) {
    SlabRender out;
    out.mat = MaterialDesc::defaultSkin();
    out.mat.specularIntensity.value = 0;
    out.mat.scattering.useCoefficients = true;
    out.mat.scattering.unitsPerMm = 1;
    SceneDesc s;
    MeshDesc box = makeBox(1, true); // flat up to its edges
    for (Vec3& p : box.positions)
        p *= Vec3(20, 20, 10);
    addMesh(s, box, Mat4(1), addMaterial(s, out.mat), 1);
    s.lights.push_back(uniformDome());
    RenderSettings rs;
    rs.width = rs.height = 4;
    rs.samplesPerPixel = spp;
    rs.seed = seed;
    rs.shading.mode = mode;
    // The pixels see 22 mm of the slab: enough irradiance samples to average out their
    // placement (at a single point, one placement is off by up to ~10% in blue).
    rs.dipole.sampleSpacingMm = 0.25f;
    out.r = render(s, lookAtCamera(Vec3(0, 0.01f, 40), Vec3(0, 0, 10), 40.0f), rs);
    const Image img = out.r.color();
    for (int i = 0; i < 16; ++i)
        out.mean += img.rgb(i % 4, i / 4) / 16.0f;
    return out;
}

} // namespace

// Under uniform light E on a flat medium, M_o = R_total E everywhere, and the Lambertian
// exit gives L_o = M_o / pi: with the dome's radiance 1 (E = pi), the pixels are R_total.
TEST(DipoleMode, SlabUnderUniformLightGivesTheClosedFormTotal) {
    const SlabRender s = renderSlab(ShadingMode::SssDipole, 4);
    const DipoleCache* cache = s.r.renderer->dipoleCache();
    ASSERT_NE(cache, nullptr);
    EXPECT_GT(cache->stats().samples, 10000u);
    const RGB total = DipoleProfile(dipoleMediumFromMaterial(s.mat, RGB(0.5f))).totalReflectance();
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: dipole mode %.4f, closed form %.4f\n", c, s.mean[c], total[c]);
        EXPECT_NEAR(s.mean[c], total[c], 0.04f * total[c]) << c;
        EXPECT_LE(s.mean[c], 1.0f);
    }
}

TEST(DipoleMode, FixedSeedRepeatsAndOtherModesBuildNoCache) {
    const SlabRender a = renderSlab(ShadingMode::SssDipole, 2, 7);
    const SlabRender b = renderSlab(ShadingMode::SssDipole, 2, 7);
    EXPECT_EQ(a.r.color().pixels, b.r.color().pixels);
    EXPECT_TRUE(allFinite(a.r.color()));
    EXPECT_EQ(renderSlab(ShadingMode::Wavelength, 1).r.renderer->dipoleCache(), nullptr);
}

TEST(Dipole, AlbedoInversionReproducesTheReflectance) {
    for (float eta : {1.0f, 1.4f}) {
        const RGB want(0.6f, 0.35f, 0.02f);
        DipoleMedium m;
        const RGB alpha = dipoleAlbedoForReflectance(want, eta);
        m.sigmaSPrime = alpha;
        m.sigmaA = RGB(1) - alpha;
        m.eta = eta;
        const RGB got = DipoleProfile(m).totalReflectance();
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[c], want[c], 1e-4f) << "eta " << eta << " channel " << c;
    }
    // An unreachable reflectance clamps to the whitest medium instead of failing.
    EXPECT_NEAR(dipoleAlbedoForReflectance(RGB(2), 1.4f).x, 1.0f, 1e-5f);
}

namespace {
// The mean red layer irradiance at a point of an open skin plane (no specular layer) lit by
// `light` alone, over 20000 estimates of `lightRays` light and `cosineRays` cosine samples.
double meanLayerIrradiance(const LightDesc& light, int lightRays, int cosineRays, bool indirect) {
    SceneDesc s;
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.specularIntensity.value = 0;
    addMesh(s, makePlane(10), Mat4(1), addMaterial(s, m), 1);
    s.lights.push_back(light);
    World w;
    std::string err;
    EXPECT_TRUE(w.build(s, WorldOptions(), &err)) << err;
    RenderSettings rs;
    const PathTracer tracer(w, rs, ModeTable(), 0, Vec3(0, 0, -1));
    SurfaceHit at;
    w.surfacePoint(0, 0, 0.3f, 0.3f, &at);
    EXPECT_GT(at.ns.z, 0.99f);
    Rng rng(3, 9);
    PathCounters c;
    double sum = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i)
        sum += tracer.layerIrradiance(at, rng, lightRays, cosineRays, indirect, c).x;
    return sum / n;
}
} // namespace

// The dipole's irradiance samples: under a uniform dome of radiance 1, an open plane receives
// pi, whatever the split between light and cosine samples (MIS with sample counts), with and
// without interreflection (nothing to interreflect here).
TEST(DipoleMode, LayerIrradianceUnderAUniformDomeIsPi) {
    for (const auto& [lightRays, cosineRays] :
         std::vector<std::pair<int, int>>{{16, 4}, {16, 0}, {0, 4}, {4, 16}})
        for (bool indirect : {false, true})
            EXPECT_NEAR(meanLayerIrradiance(uniformDome(), lightRays, cosineRays, indirect), kPi,
                        0.01 * kPi)
                << lightRays << " light, " << cosineRays << " cosine, indirect " << indirect;
}

// The same for a soft distant light overhead (a 30 degree disc of directions of total
// radiance times solid angle 2), for every split between light and cosine samples: the MIS of
// the two sample kinds counts its light once.
TEST(DipoleMode, LayerIrradianceOfASoftDistantLightIsItsIrradiance) {
    LightDesc sun;
    sun.type = LightType::Distant;
    sun.transform = lookAt(Vec3(0), Vec3(0, 0, -1), Vec3(0, 1, 0));
    sun.intensity = 2;
    sun.normalize = true;
    sun.angleDegrees = 30;
    // 2 times the mean cosine over the disc of directions, (1 + cos 15 deg) / 2.
    const double want = 2 * (1 + std::cos(15 * kPi / 180)) / 2;
    for (const auto& [lightRays, cosineRays] :
         std::vector<std::pair<int, int>>{{16, 4}, {16, 0}, {0, 64}, {4, 16}})
        EXPECT_NEAR(meanLayerIrradiance(sun, lightRays, cosineRays, true), want, 0.005 * want)
            << lightRays << " light, " << cosineRays << " cosine";
}

// The irradiance samples are stratified over each triangle, and the irradiance estimate does not
// move them: on a 40 mm square at 1 mm spacing, no point of its inside is further than
// 1.2 mm from a sample (independent uniform points leave gaps of 1.5 to 2 spacings, clumps
// that a mean near a shadow edge does not average away), and an estimate that draws seven
// random numbers gives the samples of one that draws one.
TEST(DipoleCache, SamplesAreStratifiedAndTheEstimateDoesNotMoveThem) {
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.scattering.unitsPerMm = 1;
    SceneDesc s;
    addMesh(s, makePlane(40), Mat4(1), addMaterial(s, m), 1);
    World world;
    std::string err;
    ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;
    DipoleSettings settings;
    settings.sampleSpacingMm = 1;
    auto cacheDrawing = [&](int draws) {
        const IrradianceFn fn = [draws](const SurfaceHit&, Rng& rng, PathCounters&) {
            for (int k = 0; k < draws; ++k)
                rng.next(); // as an estimate with more rays would
            return LayerIrradiance{RGB(1), RGB(0.5f)};
        };
        return DipoleCache(world, settings, fn, 11, [](int) { return true; });
    };
    const DipoleCache one = cacheDrawing(1), seven = cacheDrawing(7);
    ASSERT_TRUE(one.covers(0) && seven.covers(0));
    const std::vector<IrradianceSample>& a = one.tree(0)->samples();
    const std::vector<IrradianceSample>& b = seven.tree(0)->samples();
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i)
        ASSERT_EQ(a[i].p, b[i].p) << i;
    EXPECT_NEAR(double(a.size()), 1600.0, 4.0);
    float widestGap = 0;
    for (float y = -18; y <= 18; y += 0.25f)
        for (float x = -18; x <= 18; x += 0.25f) {
            float nearest = kInfinity;
            for (const IrradianceSample& p : a)
                nearest = std::min(nearest, glm::length(Vec2(p.p.x - x, p.p.y - y)));
            widestGap = std::max(widestGap, nearest);
        }
    std::printf("widest gap %.2f mm at 1 mm spacing\n", widestGap);
    EXPECT_LT(widestGap, 1.2f);
}
