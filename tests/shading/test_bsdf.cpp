#include "core/rng.h"
#include "core/sampling.h"
#include "shading/bsdf.h"

#include <gtest/gtest.h>

#include <vector>

using namespace dermis;

namespace {

Bsdf skinBsdf(const Vec3& wo, float rho, float m, RGB albedo = RGB(1),
              const Vec3& n = Vec3(0, 0, 1)) {
    Bsdf b;
    b.setGeometry(Vec3(0, 0, 1), wo);
    const Vec3 dn[3] = {n, n, n};
    b.setDiffuse(albedo, dn, false);
    SpecularLobe l;
    l.model = SpecularModel::KelemenBeckmann;
    l.n = n;
    l.alpha = m;
    l.scale = rho;
    l.f0 = RGB(0.028f);
    b.setSpecular(l);
    b.finalize();
    return b;
}

Bsdf ggxBsdf(const Vec3& wo, float alpha, RGB base, float coat) {
    Bsdf b;
    b.setGeometry(Vec3(0, 0, 1), wo);
    const Vec3 dn[3] = {Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(0, 0, 1)};
    b.setDiffuse(base, dn, false);
    SpecularLobe l;
    l.model = SpecularModel::GGX;
    l.alpha = alpha;
    l.f0 = RGB(0.04f);
    b.setSpecular(l);
    if (coat > 0) b.setClearcoat(coat, 0.05f, Vec3(0, 0, 1));
    b.finalize();
    return b;
}

// Reflected energy by importance sampling the BSDF (E[weight]).
RGB albedoBySampling(const Bsdf& b, int n, uint64_t seed) {
    Rng rng(seed, 1);
    RGB sum(0);
    for (int i = 0; i < n; ++i) {
        BsdfSample s;
        if (b.sample(Vec3(rng.next(), rng.next(), rng.next()), &s)) sum += s.weight;
    }
    return sum / float(n);
}

// The same by uniform hemisphere sampling of eval (independent of the sampling code).
RGB albedoByQuadrature(const Bsdf& b, int n, uint64_t seed) {
    Rng rng(seed, 2);
    RGB sum(0);
    for (int i = 0; i < n; ++i) {
        Vec3 d = sampleUniformSphere(Vec2(rng.next(), rng.next()));
        d.z = std::abs(d.z);
        float pdf;
        sum += b.eval(d, &pdf) * (2 * kPi);
    }
    return sum / float(n);
}

Vec3 dirFromTheta(float theta) {
    return Vec3(std::sin(theta), 0, std::cos(theta));
}

} // namespace

TEST(Bsdf, DiffuseOnlyWhiteFurnaceIsExact) {
    for (float theta : {0.0f, 0.5f, 1.0f, 1.4f}) {
        const Bsdf b = skinBsdf(dirFromTheta(theta), 0.0f, 0.3f, RGB(0.8f));
        const RGB a = albedoBySampling(b, 200000, 1);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(a[c], 0.8f, 0.8f * 0.01f) << theta;
    }
}

TEST(Bsdf, SkinNeverReflectsMoreThanItReceives) {
    for (float m : {0.05f, 0.15f, 0.3f, 0.6f, 1.0f})
        for (float theta : {0.0f, 0.6f, 1.2f, 1.5f}) {
            const Bsdf b = skinBsdf(dirFromTheta(theta), 1.0f, m, RGB(1));
            const RGB q = albedoByQuadrature(b, 400000, 3);
            const RGB s = albedoBySampling(b, 200000, 4);
            EXPECT_LE(maxComponent(q), 1.015f) << "m " << m << " theta " << theta;
            EXPECT_LE(maxComponent(s), 1.015f) << "m " << m << " theta " << theta;
            // Sampling and quadrature estimate the same integral.
            EXPECT_NEAR(s.x, q.x, 0.03f) << "m " << m << " theta " << theta;
        }
}

TEST(Bsdf, PreviewSurfaceWithClearcoatConservesEnergy) {
    for (float alpha : {0.01f, 0.2f, 0.8f})
        for (float theta : {0.2f, 1.0f, 1.45f}) {
            const Bsdf b = ggxBsdf(dirFromTheta(theta), alpha, RGB(1), 1.0f);
            const RGB q = albedoByQuadrature(b, 400000, 5);
            EXPECT_LE(maxComponent(q), 1.02f) << alpha << " " << theta;
        }
}

TEST(Bsdf, Reciprocity) {
    Rng rng(9, 9);
    for (int i = 0; i < 200; ++i) {
        const Vec3 a = glm::normalize(sampleCosineHemisphere(Vec2(rng.next(), rng.next())) +
                                      Vec3(0, 0, 0.05f));
        const Vec3 c = glm::normalize(sampleCosineHemisphere(Vec2(rng.next(), rng.next())) +
                                      Vec3(0, 0, 0.05f));
        for (int kind = 0; kind < 2; ++kind) {
            const Bsdf ba = kind ? ggxBsdf(a, 0.3f, RGB(0.6f), 0.5f)
                                 : skinBsdf(a, 0.5f, 0.3f, RGB(0.6f, 0.4f, 0.3f));
            const Bsdf bc = kind ? ggxBsdf(c, 0.3f, RGB(0.6f), 0.5f)
                                 : skinBsdf(c, 0.5f, 0.3f, RGB(0.6f, 0.4f, 0.3f));
            float p;
            // eval includes cos(theta_i): f(a->c) = eval_a(c)/c.z, f(c->a) = eval_c(a)/a.z.
            const RGB fac = ba.eval(c, &p) / c.z, fca = bc.eval(a, &p) / a.z;
            for (int k = 0; k < 3; ++k)
                EXPECT_NEAR(fac[k], fca[k], 2e-3f * std::max(1.0f, fac[k])) << kind;
        }
    }
}

// Chi-square test of a sampler against its pdf over a (cos theta, phi) grid.
static double chiSquare(const Bsdf& b, int n, uint64_t seed, int* dof) {
    const int nt = 16, np = 32;
    std::vector<double> observed(nt * np, 0), expected(nt * np, 0);
    Rng rng(seed, 3);
    for (int i = 0; i < n; ++i) {
        BsdfSample s;
        if (!b.sample(Vec3(rng.next(), rng.next(), rng.next()), &s)) continue;
        const float ct = clamp01(s.wi.z);
        float phi = std::atan2(s.wi.y, s.wi.x);
        if (phi < 0) phi += kTwoPi;
        observed[std::min(int(ct * nt), nt - 1) * np + std::min(int(phi / kTwoPi * np), np - 1)] +=
            1;
    }
    // Expected counts: integrate the pdf over each cell (cos theta and phi are uniform in solid
    // angle).
    const int sub = 12;
    for (int t = 0; t < nt; ++t)
        for (int ph = 0; ph < np; ++ph) {
            double acc = 0;
            for (int i = 0; i < sub; ++i)
                for (int j = 0; j < sub; ++j) {
                    const float ct = (t + (i + 0.5f) / sub) / nt,
                                phi = (ph + (j + 0.5f) / sub) / np * kTwoPi;
                    const float st = safeSqrt(1 - ct * ct);
                    acc += b.pdf(Vec3(st * std::cos(phi), st * std::sin(phi), ct));
                }
            expected[t * np + ph] = acc / (sub * sub) * (1.0 / nt) * (kTwoPi / np) * n;
        }
    // Pool cells with small expectation (standard practice).
    double chi = 0, pooledO = 0, pooledE = 0;
    *dof = -1;
    for (size_t i = 0; i < observed.size(); ++i) {
        if (expected[i] < 5) {
            pooledO += observed[i];
            pooledE += expected[i];
            continue;
        }
        chi += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
        ++*dof;
    }
    if (pooledE >= 5) {
        chi += (pooledO - pooledE) * (pooledO - pooledE) / pooledE;
        ++*dof;
    }
    return chi;
}

TEST(Bsdf, ChiSquareOfEachLobe) {
    struct Case {
        const char* name;
        Bsdf b;
    };
    const Vec3 wo = dirFromTheta(0.7f);
    std::vector<Case> cases;
    cases.push_back({"diffuse", skinBsdf(wo, 0, 0.3f, RGB(0.7f))});
    cases.push_back({"skin spec+diffuse", skinBsdf(wo, 1.0f, 0.3f, RGB(0.2f))});
    cases.push_back({"skin rough", skinBsdf(wo, 1.0f, 0.7f, RGB(0.1f))});
    cases.push_back({"ggx", ggxBsdf(wo, 0.25f, RGB(0.05f), 0)});
    cases.push_back({"ggx+coat", ggxBsdf(wo, 0.5f, RGB(0.3f), 1.0f)});
    {
        // Per-channel diffuse normals: the mixture of three cosine lobes.
        Bsdf b;
        b.setGeometry(Vec3(0, 0, 1), wo);
        const Vec3 dn[3] = {glm::normalize(Vec3(0.3f, 0, 1)), glm::normalize(Vec3(0, 0.4f, 1)),
                            glm::normalize(Vec3(-0.2f, -0.3f, 1))};
        b.setDiffuse(RGB(0.8f, 0.5f, 0.3f), dn, true);
        b.finalize();
        cases.push_back({"per-channel diffuse", b});
    }
    {
        // A specular normal apart from the diffuse normal, seen at a grazing angle: a rough
        // lobe's samples reach below the specular normal's horizon while staying above the
        // surface, where the lobe has no density. Kept (as they were), they were weighted by
        // the diffuse pdf alone: this case failed before the sampler rejected them.
        Bsdf b;
        const Vec3 grazing = glm::normalize(Vec3(0.985f, 0.05f, 0.174f));
        b.setGeometry(Vec3(0, 0, 1), grazing);
        const Vec3 up(0, 0, 1), dn[3] = {up, up, up};
        b.setDiffuse(RGB(0.3f), dn, false);
        SpecularLobe l;
        l.model = SpecularModel::KelemenBeckmann;
        l.n = glm::normalize(Vec3(0.4f, 0, 1));
        l.alpha = 0.6f;
        l.scale = 1;
        l.f0 = RGB(0.028f);
        b.setSpecular(l);
        b.finalize();
        cases.push_back({"tilted specular normal, grazing view", b});
    }
    for (const Case& c : cases) {
        int dof = 0;
        const double chi = chiSquare(c.b, 400000, 11, &dof);
        // 99.9th percentile of chi-square, Wilson-Hilferty approximation.
        const double z = 3.09, k = dof;
        const double limit = k * std::pow(1 - 2 / (9 * k) + z * std::sqrt(2 / (9 * k)), 3);
        EXPECT_LT(chi, limit) << c.name << " dof " << dof;
    }
}

TEST(Bsdf, BentNormalsNeverGiveBlackOrNaN) {
    // A shading normal far below the surface at grazing view.
    const Vec3 wo = glm::normalize(Vec3(1, 0, 0.02f));
    const Vec3 bad = glm::normalize(Vec3(-1, 0, -0.3f));
    const Bsdf b = skinBsdf(wo, 0.18f, 0.3f, RGB(0.6f), bad);
    Rng rng(1, 5);
    RGB total(0);
    for (int i = 0; i < 2000; ++i) {
        BsdfSample s;
        if (b.sample(Vec3(rng.next(), rng.next(), rng.next()), &s)) {
            ASSERT_TRUE(isFinite(s.weight));
            ASSERT_GE(s.weight.x, 0.0f);
            total += s.weight;
        }
        Vec3 d = sampleUniformSphere(Vec2(rng.next(), rng.next()));
        float p;
        const RGB f = b.eval(d, &p);
        ASSERT_TRUE(isFinite(f));
        ASSERT_TRUE(std::isfinite(p));
    }
    EXPECT_GT(maxComponent(total), 0.0f);
    const Vec3 fixed = bendShadingNormal(bad, Vec3(0, 0, 1), wo);
    EXPECT_GT(glm::dot(fixed, Vec3(0, 0, 1)), 0.0f);
    EXPECT_GT(glm::dot(fixed, wo), 0.0f);
}

TEST(Bsdf, EqualChannelNormalsGiveSingleNormalShading) {
    const Vec3 wo = dirFromTheta(0.4f), n = glm::normalize(Vec3(0.2f, 0.1f, 1));
    Bsdf a, b;
    a.setGeometry(Vec3(0, 0, 1), wo);
    b.setGeometry(Vec3(0, 0, 1), wo);
    const Vec3 dn[3] = {n, n, n};
    a.setDiffuse(RGB(0.7f, 0.5f, 0.4f), dn, true);
    b.setDiffuse(RGB(0.7f, 0.5f, 0.4f), dn, false);
    a.finalize();
    b.finalize();
    EXPECT_FALSE(a.perChannel());
    Rng rng(2, 2);
    for (int i = 0; i < 100; ++i) {
        const Vec3 d = sampleCosineHemisphere(Vec2(rng.next(), rng.next()));
        float pa, pb;
        EXPECT_EQ(a.eval(d, &pa), b.eval(d, &pb));
        EXPECT_EQ(pa, pb);
    }
}

TEST(Bsdf, ZeroAndFullRoughnessStayFinite) {
    for (float m : {0.0f, 1.0f})
        for (float theta : {0.0f, 1.2f, 1.56f}) {
            const Bsdf b = skinBsdf(dirFromTheta(theta), 0.5f, m);
            const Bsdf g = ggxBsdf(dirFromTheta(theta), m, RGB(0.5f), 1.0f);
            const RGB a = albedoBySampling(b, 20000, 7), c = albedoBySampling(g, 20000, 8);
            EXPECT_TRUE(isFinite(a));
            EXPECT_TRUE(isFinite(c));
        }
}

// The albedo tables (directionalAlbedo) against a dense stratified estimate of the same
// integral, at table nodes (no interpolation): E(mu) = int f cos dwi with F = 1. (Tables of
// 1024 samples stratified in one dimension were up to 0.022 off; a jittered 16 x 16 grid is
// within 0.0085.)
TEST(Bsdf, AlbedoTablesMatchADenseEstimate) {
    double worst = 0;
    for (const SpecularModel model : {SpecularModel::GGX, SpecularModel::KelemenBeckmann})
        for (const int a : {2, 9, 19, 31})
            for (const int m : {3, 15, 31}) {
                SpecularLobe l;
                l.model = model;
                l.alpha = std::max(float(a) / 31, 1e-3f);
                l.f0 = RGB(1);
                const float mu = float(m) / 31;
                const Vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
                constexpr int kGrid = 384;
                double sum = 0;
                for (int i = 0; i < kGrid; ++i)
                    for (int j = 0; j < kGrid; ++j) {
                        const Vec3 u((i + 0.5f) / kGrid, (j + 0.5f) / kGrid, 0.5f);
                        const Vec3 wi = microfacet::lobeSampleLocal(l, wo, u);
                        const float p = microfacet::lobePdfLocal(l, wo, wi);
                        if (p > 0 && wi.z > 0) sum += microfacet::lobeEvalLocal(l, wo, wi).x / p;
                    }
                const double reference = std::min(sum / (kGrid * kGrid), 1.0);
                const double table = microfacet::directionalAlbedo(model, mu, l.alpha, RGB(1), 1).x;
                worst = std::max(worst, std::abs(table - reference));
                EXPECT_NEAR(table, reference, 0.01)
                    << (model == SpecularModel::GGX ? "GGX" : "Beckmann") << " alpha " << l.alpha
                    << " mu " << mu;
            }
    std::printf("largest difference from the dense estimate: %.5f\n", worst);
}
