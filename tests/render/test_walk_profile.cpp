// The random walk's tabulated exit profile (render/walk_profile.h): the committed table is its
// simulation, it describes the engine's own walk, and its density and fractions agree.
#include "common/render_helpers.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "render/random_walk.h"
#include "render/walk_profile.h"

#include <gtest/gtest.h>

using namespace dermis;
using namespace dermis::test;

namespace {

// The albedo route's default skin in a scene in millimetres (index-matched: tabulated).
MaterialDesc skin() {
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.diffuseColor.value = RGB(0.63f, 0.42f, 0.34f);
    m.specularIntensity.value = 0;
    m.scattering.unitsPerMm = 1;
    return m;
}

Medium skinMedium() {
    const MaterialDesc m = skin();
    return mediumFromMaterial(m.scattering, m.diffuseColor.value);
}

} // namespace

// A fresh simulation of other walks and another seed gives the committed table back, within
// its Monte Carlo noise: the table is neither stale (another grid, another walk) nor edited.
TEST(WalkProfile, CommittedTableIsTheSimulation) {
    const WalkTable& committed = committedWalkTable();
    ASSERT_GT(committed.walks, 0) << "render/walk_profile_table.inc holds no simulation";
    const WalkTable fresh = simulateWalkTable(200000, 5000, 12345);
    float worstWithin = 0, worstReflectance = 0;
    for (size_t k = 0; k < fresh.within.size(); ++k)
        worstWithin = std::max(worstWithin, std::abs(fresh.within[k] - committed.within[k]));
    for (size_t i = 0; i < fresh.reflectance.size(); ++i)
        worstReflectance =
            std::max(worstReflectance, std::abs(fresh.reflectance[i] - committed.reflectance[i]));
    // The slabs, from 5000 walks each (a standard deviation of 0.007 at most).
    float worstSlab = 0;
    for (size_t k = 0; k < fresh.slabTransmittance.size(); ++k)
        worstSlab = std::max({worstSlab,
                              std::abs(fresh.slabTransmittance[k] - committed.slabTransmittance[k]),
                              std::abs(fresh.slabReflectance[k] - committed.slabReflectance[k])});
    std::printf("largest difference: fraction within %.4f, reflectance %.4f, slabs %.4f\n",
                worstWithin, worstReflectance, worstSlab);
    EXPECT_LT(worstWithin, 0.01f);
    EXPECT_LT(worstReflectance, 0.005f);
    EXPECT_LT(worstSlab, 0.03f);
    // The thickest slab reflects what the half-space does.
    for (int i = 0; i < WalkTableGrid::kAlbedos; ++i)
        EXPECT_NEAR(committed.slabReflectance[size_t(i + 1) * WalkTableGrid::kThicknesses - 1],
                    committed.reflectance[size_t(i)], 0.01f)
            << "albedo " << WalkTableGrid::albedoOfRow(i);
}

// The engine's own random walk (randomWalk on a World: Embree, the medium's coefficients, the
// hero-wavelength MIS), entering a 100 mm slab of the default skin at one point as the renderer
// enters skin: the share of its light that leaves beyond 0.5, 1, 2 and 4 mm, and all it
// returns, are the table's.
TEST(WalkProfile, DescribesTheEnginesWalk) {
    SceneDesc s;
    MeshDesc box = makeBox(1, true);
    for (Vec3& p : box.positions)
        p *= Vec3(50, 50, 25);
    addMesh(s, box, Mat4(1), addMaterial(s, skin()), 1);
    World world;
    std::string err;
    ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;
    Ray down;
    down.o = Vec3(0.1f, -0.2f, 30);
    down.d = Vec3(0, 0, -1);
    SurfaceHit entry;
    ASSERT_TRUE(world.intersect(down, &entry));
    const Medium medium = skinMedium();
    const float radii[] = {0.5f, 1, 2, 4};
    RGB beyond[4] = {RGB(0), RGB(0), RGB(0), RGB(0)};
    RGB total(0);
    const int walks = 100000;
    for (int i = 0; i < walks; ++i) {
        Rng rng(99, uint64_t(i));
        const Vec3 dirIn =
            Frame(Vec3(0, 0, -1)).toWorld(sampleCosineHemisphere(Vec2(rng.next(), rng.next())));
        WalkResult walk;
        if (!randomWalk(world, entry, dirIn, medium, rng, &walk, 1 << 14)) continue;
        if (!(walk.exitNormal.z > 0.5f)) continue; // not the top
        const float r = glm::length(Vec2(walk.exit.p - entry.p));
        total += walk.weight;
        for (int k = 0; k < 4; ++k)
            if (r > radii[k]) beyond[k] += walk.weight;
    }
    const WalkProfile profile(medium);
    const RGB reflectance = profile.totalReflectance();
    for (int c = 0; c < 3; ++c) {
        std::printf("channel %d: reflectance walk %.4f table %.4f\n", c, total[c] / walks,
                    reflectance[c]);
        EXPECT_NEAR(total[c] / walks, reflectance[c], 0.02f * reflectance[c]) << c;
        for (int k = 0; k < 4; ++k) {
            const float walkFar = beyond[k][c] / total[c];
            const float tableFar = 1 - profile.fractionWithin(radii[k])[c];
            std::printf("  beyond %.1f mm: walk %.4f table %.4f\n", radii[k], walkFar, tableFar);
            EXPECT_NEAR(walkFar, tableFar, 0.012f) << "channel " << c << ", " << radii[k] << " mm";
        }
    }
}

// The density rd integrates (2 pi r rd(r) dr) to the reflectance times the fraction within,
// through the disc below the grid, the log-spaced columns and the tail beyond.
TEST(WalkProfile, DensitiesIntegrateToTheFractionWithinAndTheSlabTransmittance) {
    Medium m = skinMedium();
    m.sigmaS *= 1000.0f; // scene units a thousandth of the mm: the grid's far end within reach
    m.sigmaT *= 1000.0f;
    const WalkProfile profile(m);
    const float radii[] = {1e-7f, 1e-4f, 2e-3f, 0.05f, 3.0f};
    for (float radius : radii) {
        // The trapezoid rule on log-spaced steps from radius 1e-9.
        double sum[3] = {0, 0, 0};
        const int steps = 20000;
        const double r0 = 1e-9, ratio = std::pow(double(radius) / r0, 1.0 / steps);
        double a = 0;
        for (int i = 0; i <= steps; ++i) {
            const double b = i == 0 ? r0 : a * ratio;
            const RGB fa = profile.rd(float(a)), fb = profile.rd(float(b));
            for (int c = 0; c < 3; ++c)
                sum[c] += 0.5 * (2 * kPi * a * fa[c] + 2 * kPi * b * fb[c]) * (b - a);
            a = b;
        }
        const RGB want = profile.totalReflectance() * profile.fractionWithin(radius);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(sum[c], want[c], 0.01 * profile.totalReflectance()[c])
                << "radius " << radius << " channel " << c;
    }
    // The transmission density over a slab's far face, from the thickness out (r dr = rho d
    // rho): the slab's transmittance. Log-spaced steps to 1e4 mean free paths.
    for (float thickness : {2e-6f, 5e-4f, 1e-3f, 2e-3f, 4e-3f}) {
        double sum[3] = {0, 0, 0};
        const int steps = 20000;
        const double ratio = std::pow(10.0 / thickness, 1.0 / steps);
        for (double a = thickness, i = 0; i < steps; ++i, a *= ratio) {
            const double b = a * ratio;
            const RGB fa = profile.transmissionDensity(float(a)),
                      fb = profile.transmissionDensity(float(b));
            for (int c = 0; c < 3; ++c)
                sum[c] += 0.5 * (2 * kPi * a * fa[c] + 2 * kPi * b * fb[c]) * (b - a);
        }
        const RGB want = profile.slabTransmittance(thickness);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(sum[c], want[c], 0.01) << "thickness " << thickness << " channel " << c;
    }
}

// Absurd radii and media give finite values, fractions within 0 to 1 that never decrease.
TEST(WalkProfile, AbsurdInputStaysFinite) {
    Medium odd;
    odd.sigmaS = RGB(std::nanf(""), 0, kInfinity);
    odd.sigmaT = RGB(1, 0, kInfinity);
    for (const Medium& m : {skinMedium(), odd}) {
        const WalkProfile profile(m);
        EXPECT_TRUE(isFinite(profile.totalReflectance()));
        RGB last(0);
        for (float r : {-1.0f, 0.0f, 1e-30f, 1e-3f, 1.0f, 1e3f, 1e30f, kInfinity, std::nanf("")}) {
            const RGB f = profile.fractionWithin(r), d = profile.rd(r);
            EXPECT_TRUE(isFinite(f) && isFinite(d)) << r;
            EXPECT_TRUE(glm::all(glm::greaterThanEqual(f, RGB(0))) &&
                        glm::all(glm::lessThanEqual(f, RGB(1))))
                << r;
            EXPECT_GE(std::min({d.x, d.y, d.z}), 0.0f) << r;
            // The slab's: fractions within 0 and 1, a density at least 0, however absurd.
            const RGB t = profile.slabTransmittance(r), sr = profile.slabReflectance(r),
                      td = profile.transmissionDensity(r), kept = profile.reflectanceKept(RGB(r));
            for (const RGB& fraction : {t, sr, kept})
                EXPECT_TRUE(isFinite(fraction) &&
                            glm::all(glm::greaterThanEqual(fraction, RGB(0))) &&
                            glm::all(glm::lessThanEqual(fraction, RGB(1))))
                    << r;
            EXPECT_TRUE(isFinite(td) && glm::all(glm::greaterThanEqual(td, RGB(0)))) << r;
            if (!std::isnan(r)) {
                EXPECT_TRUE(glm::all(glm::greaterThanEqual(f, last))) << r;
                last = f;
            }
        }
    }
}
